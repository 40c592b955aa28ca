//! One key of the table: its name, its codec (what kind of value it takes), where the value lives
//! (a field of `Params`, with its place in the recording, or of `Runtime`), who reads it (its
//! codec alone, or a rule of `validate.rs` with other keys) and its documentation. `Entry` is a
//! key without its value's type, so that the table is one list.

use hgmp_model::params::Params;

use crate::error::ConfigError;
use crate::fields::Fields;
use crate::keys::Kind;
use crate::raw::{Given, Raw};
use crate::record::{Encoding, Recorded, Slot};
use crate::{Mission, Runtime};

/// What a key's value is: its TOML type, how the docs show it, how a recording holds it.
pub(crate) trait Codec: Sync + 'static {
    type Field: 'static;
    fn kind(&self) -> Kind;
    /// A value as the docs show it (TOML text where it is one).
    fn show(&self, value: &Self::Field) -> String;
    /// The values allowed, as the docs show them.
    fn allowed(&self) -> String;
    fn encoding(&self) -> Encoding;
    /// What a recorded value means, for docs/recording.md.
    fn describe_record(&self) -> String;
    /// The recorded value, or why there is none (a value the key has no word for).
    fn record(&self, value: &Self::Field) -> Result<Recorded, String>;
    /// The value of a recorded one, or why not: `"7, allowed 0..=1"`.
    fn unrecord(&self, value: Recorded) -> Result<Self::Field, String>;
}

/// A codec that can read a key's value on its own, with no other key.
pub(crate) trait Read: Codec {
    /// The value given for `key`, checked, or `default` when none was given.
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &Self::Field,
        f: &Fields<'_>,
    ) -> Result<Self::Field, ConfigError>;
}

type ReadFn<C> = fn(
    &C,
    &'static str,
    Option<&Given>,
    &<C as Codec>::Field,
    &Fields<'_>,
) -> Result<<C as Codec>::Field, ConfigError>;

/// The codec reads the key's value alone.
pub(crate) const fn alone<C: Read>() -> Option<ReadFn<C>> {
    Some(C::read)
}

/// A field of `Params`, and its place in the recording (`None`: another key's slot holds it).
pub(crate) struct Model<T: 'static> {
    pub get: fn(&Params) -> &T,
    pub set: fn(&mut Params) -> &mut T,
    pub record: Option<Slot>,
}

/// A field of `Runtime` (never recorded: it cannot change a mission).
pub(crate) struct Run<T: 'static> {
    pub get: fn(&Runtime) -> &T,
    pub set: fn(&mut Runtime) -> &mut T,
}

/// `model!(hunter_margins.alpha, at 19)`: the field of `Params` and its recording slot.
macro_rules! model {
    ($($field:ident).+) => {
        $crate::entry::Model {
            get: |p| &p.$($field).+,
            set: |p| &mut p.$($field).+,
            record: None,
        }
    };
    ($($field:ident).+, at $index:literal) => {
        $crate::entry::Model {
            get: |p| &p.$($field).+,
            set: |p| &mut p.$($field).+,
            record: Some($crate::record::Slot {
                index: $index,
                since: $crate::record::FIRST_FORMAT,
            }),
        }
    };
    ($($field:ident).+, at $index:literal since $version:literal) => {
        $crate::entry::Model {
            get: |p| &p.$($field).+,
            set: |p| &mut p.$($field).+,
            record: Some($crate::record::Slot { index: $index, since: $version }),
        }
    };
}

/// `runtime!(spin_us)`: the field of `Runtime`.
macro_rules! runtime {
    ($field:ident) => {
        $crate::entry::Run {
            get: |r| &r.$field,
            set: |r| &mut r.$field,
        }
    };
}

pub(crate) use {model, runtime};

/// Where a key's value lives.
pub(crate) trait Place<T>: Sync + Sized + 'static {
    fn get<'a>(&self, m: &'a Mission) -> &'a T;
    fn set<'a>(&self, m: &'a mut Mission) -> &'a mut T;
    /// The key as the recording holds it, if it is a key of the model.
    fn recorder<C: Codec<Field = T>>(key: &Key<C, Self>) -> Option<&dyn Recorder>;
}

impl<T: 'static> Place<T> for Model<T> {
    fn get<'a>(&self, m: &'a Mission) -> &'a T {
        (self.get)(&m.params)
    }
    fn set<'a>(&self, m: &'a mut Mission) -> &'a mut T {
        (self.set)(&mut m.params)
    }
    fn recorder<C: Codec<Field = T>>(key: &Key<C, Self>) -> Option<&dyn Recorder> {
        Some(key)
    }
}

impl<T: 'static> Place<T> for Run<T> {
    fn get<'a>(&self, m: &'a Mission) -> &'a T {
        (self.get)(&m.runtime)
    }
    fn set<'a>(&self, m: &'a mut Mission) -> &'a mut T {
        (self.set)(&mut m.runtime)
    }
    fn recorder<C: Codec<Field = T>>(_: &Key<C, Self>) -> Option<&dyn Recorder> {
        None
    }
}

/// A key's documentation: one line on what it does, and the text of the default and the
/// allowed values where the codec cannot say it (a formula, a rule between keys).
#[derive(Clone, Copy)]
pub(crate) struct Doc {
    meaning: &'static str,
    default: Option<&'static str>,
    allowed: Option<&'static str>,
    note: &'static str,
}

/// The documentation `meaning`; the default and allowed values are the codec's.
pub(crate) const fn doc(meaning: &'static str) -> Doc {
    Doc {
        meaning,
        default: None,
        allowed: None,
        note: "",
    }
}

impl Doc {
    /// The default is not a value (`none`, a formula).
    pub const fn default_is(self, text: &'static str) -> Doc {
        Doc {
            default: Some(text),
            ..self
        }
    }
    /// The allowed values depend on other keys.
    pub const fn allowed_is(self, text: &'static str) -> Doc {
        Doc {
            allowed: Some(text),
            ..self
        }
    }
    /// A rule after the allowed values (`; not both rho 0`).
    pub const fn note(self, text: &'static str) -> Doc {
        Doc { note: text, ..self }
    }
}

/// One configuration key.
pub(crate) struct Key<C: Codec, P: Place<C::Field>> {
    /// Dotted, as in config files: `gatherer.queue`.
    pub name: &'static str,
    pub codec: C,
    pub place: P,
    /// `alone()`: the codec reads it; `None`: a rule of `validate.rs` reads it with other keys.
    pub read: Option<ReadFn<C>>,
    pub doc: Doc,
}

/// A key of any value type, for the table.
pub(crate) trait Entry: Sync {
    fn name(&self) -> &'static str;
    fn kind(&self) -> Kind;
    /// Read the key's value (or keep its default) into `m`; nothing for a key a rule reads.
    fn read(&self, raw: &Raw, f: &Fields<'_>, m: &mut Mission) -> Result<(), ConfigError>;
    /// The default as documented, from `defaults` (the paper's mission, `Runtime::default()`).
    fn default_text(&self, defaults: &Mission) -> String;
    /// The key's value in `m`, as TOML text where it is one.
    fn value_text(&self, m: &Mission) -> String;
    fn allowed_text(&self) -> String;
    fn meaning(&self) -> &'static str;
    /// The key as a recording holds it; `None` for the runtime's keys.
    fn model(&self) -> Option<&dyn Recorder>;
}

/// A key of the model, as a recording holds it.
pub(crate) trait Recorder: Sync {
    fn slot(&self) -> Option<Slot>;
    fn encoding(&self) -> Encoding;
    fn describe(&self) -> String;
    fn get(&self, params: &Params) -> Result<Recorded, String>;
    fn set(&self, params: &mut Params, value: Recorded) -> Result<(), String>;
}

impl<C: Codec, P: Place<C::Field>> Entry for Key<C, P> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn kind(&self) -> Kind {
        self.codec.kind()
    }
    fn read(&self, raw: &Raw, f: &Fields<'_>, m: &mut Mission) -> Result<(), ConfigError> {
        if let Some(read) = self.read {
            let value = read(
                &self.codec,
                self.name,
                raw.get(self.name),
                self.place.get(m),
                f,
            )?;
            *self.place.set(m) = value;
        }
        Ok(())
    }
    fn default_text(&self, defaults: &Mission) -> String {
        match self.doc.default {
            Some(text) => text.to_owned(),
            None => self.codec.show(self.place.get(defaults)),
        }
    }
    fn value_text(&self, m: &Mission) -> String {
        self.codec.show(self.place.get(m))
    }
    fn allowed_text(&self) -> String {
        let allowed = match self.doc.allowed {
            Some(text) => text.to_owned(),
            None => self.codec.allowed(),
        };
        allowed + self.doc.note
    }
    fn meaning(&self) -> &'static str {
        self.doc.meaning
    }
    fn model(&self) -> Option<&dyn Recorder> {
        P::recorder(self)
    }
}

impl<C: Codec> Recorder for Key<C, Model<C::Field>> {
    fn slot(&self) -> Option<Slot> {
        self.place.record
    }
    fn encoding(&self) -> Encoding {
        self.codec.encoding()
    }
    fn describe(&self) -> String {
        self.codec.describe_record()
    }
    fn get(&self, params: &Params) -> Result<Recorded, String> {
        self.codec
            .record((self.place.get)(params))
            .map_err(|why| format!("{} = {why}", self.name))
    }
    fn set(&self, params: &mut Params, value: Recorded) -> Result<(), String> {
        let v = self
            .codec
            .unrecord(value)
            .map_err(|why| format!("{} = {why}", self.name))?;
        *(self.place.set)(params) = v;
        Ok(())
    }
}
