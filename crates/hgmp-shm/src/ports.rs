//! The iceoryx2 flavour every process of a mission uses (inter-process, the mission's own
//! config), and the types of the ports it holds.

use hgmp_proto::gatherer_to_hunter::ResponseWire;
use hgmp_proto::hunter_to_gatherer::RequestWire;
use iceoryx2::port::client::Client;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::server::Server;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::ipc;
use iceoryx2::service::port_factory::{publish_subscribe, request_response};

/// The service flavour: processes on one host, over shared memory.
pub type S = ipc::Service;
pub type Pub<T> = Publisher<S, T, ()>;
pub type Sub<T> = Subscriber<S, T, ()>;
pub type RrClient = Client<S, RequestWire, (), ResponseWire, ()>;
pub type RrServer = Server<S, RequestWire, (), ResponseWire, ()>;
/// A publish/subscribe service; holding it keeps the service alive.
pub type PubSub<T> = publish_subscribe::PortFactory<S, T, ()>;
/// A gatherer's request/response service.
pub type Rr = request_response::PortFactory<S, RequestWire, (), ResponseWire, ()>;
/// The `peer` service (`create_peers`).
pub type PeerFactory = PubSub<[hgmp_proto::gatherer_to_gatherer::PeerWire]>;
