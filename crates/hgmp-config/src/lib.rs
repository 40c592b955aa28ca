//! Mission configuration (stub, being written).
