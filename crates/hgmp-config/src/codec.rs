//! The kinds of value a key takes, each with its check, its documentation and its recorded form:
//! a ranged integer, a number with a test, a choice among words (or numbers), a flag, and the
//! grid's obstacles. The table gives every key one of these; the messages are the same for every
//! key of a kind.

use std::fmt::Display;

use hgmp_model::limits::allocator_name_ok;
use hgmp_model::params::{Allocator, Obstacles};

use crate::entry::{Codec, Read};
use crate::error::ConfigError;
use crate::fields::{Fields, allowed_words};
use crate::keys::Kind;
use crate::raw::Given;
use crate::record::{Encoding, Recorded};
use crate::schema::show_f64;

/// The recorded value does not fit: `7, allowed 0..=1`.
fn refused(value: impl Display, allowed: impl Display) -> String {
    format!("{value}, allowed {allowed}")
}

fn wrong(value: &Recorded, encoding: Encoding) -> String {
    refused(
        format!("{value:?}"),
        format!("a value of encoding {encoding:?}"),
    )
}

fn integer(given: Option<&Given>) -> Option<i64> {
    match given {
        Some(Given::Integer(i)) => Some(*i),
        _ => None,
    }
}

/// An integer in `lo..=hi`.
pub(crate) struct Int(pub u32, pub u32);

impl Codec for Int {
    type Field = u32;
    fn kind(&self) -> Kind {
        Kind::Integer
    }
    fn show(&self, value: &u32) -> String {
        value.to_string()
    }
    fn allowed(&self) -> String {
        format!("{}..={}", self.0, self.1)
    }
    fn encoding(&self) -> Encoding {
        Encoding::Uint
    }
    fn describe_record(&self) -> String {
        "u32".into()
    }
    fn record(&self, value: &u32) -> Result<Recorded, String> {
        Ok(Recorded::Uint(*value))
    }
    fn unrecord(&self, value: Recorded) -> Result<u32, String> {
        match value {
            Recorded::Uint(v) => Ok(v),
            other => Err(wrong(&other, Encoding::Uint)),
        }
    }
}

impl Read for Int {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &u32,
        f: &Fields<'_>,
    ) -> Result<u32, ConfigError> {
        f.uint(key, integer(given), *default, self.0..=self.1, "")
    }
}

/// A 64-bit integer in `lo..=hi` (the runtime's times).
pub(crate) struct Int64(pub u64, pub u64);

impl Codec for Int64 {
    type Field = u64;
    fn kind(&self) -> Kind {
        Kind::Integer
    }
    fn show(&self, value: &u64) -> String {
        value.to_string()
    }
    fn allowed(&self) -> String {
        format!("{}..={}", self.0, self.1)
    }
    fn encoding(&self) -> Encoding {
        Encoding::Uint64
    }
    fn describe_record(&self) -> String {
        "u64".into()
    }
    fn record(&self, value: &u64) -> Result<Recorded, String> {
        Ok(Recorded::Uint64(*value))
    }
    fn unrecord(&self, value: Recorded) -> Result<u64, String> {
        match value {
            Recorded::Uint64(v) => Ok(v),
            other => Err(wrong(&other, Encoding::Uint64)),
        }
    }
}

impl Read for Int64 {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &u64,
        f: &Fields<'_>,
    ) -> Result<u64, ConfigError> {
        f.uint64(key, integer(given), *default, self.0..=self.1)
    }
}

/// The mission's seed: any non-negative TOML integer.
pub(crate) struct Seed;

impl Codec for Seed {
    type Field = u64;
    fn kind(&self) -> Kind {
        Kind::Integer
    }
    fn show(&self, value: &u64) -> String {
        value.to_string()
    }
    fn allowed(&self) -> String {
        format!("0..={}", i64::MAX)
    }
    fn encoding(&self) -> Encoding {
        Encoding::Uint64
    }
    fn describe_record(&self) -> String {
        "u64".into()
    }
    fn record(&self, value: &u64) -> Result<Recorded, String> {
        Ok(Recorded::Uint64(*value))
    }
    fn unrecord(&self, value: Recorded) -> Result<u64, String> {
        Int64(0, u64::MAX).unrecord(value)
    }
}

impl Read for Seed {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &u64,
        f: &Fields<'_>,
    ) -> Result<u64, ConfigError> {
        f.seed(key, integer(given), *default)
    }
}

/// Which numbers a number key takes.
#[derive(Clone, Copy)]
pub(crate) enum Test {
    /// `lo..=hi`.
    Range(f64, f64),
    /// `>= 0`.
    NonNegative,
    /// `0 < r <= max`.
    Positive(f64),
    /// `0 <= p < below` (a probability, a density).
    Below(f64),
}

impl Test {
    fn holds(self, x: f64) -> bool {
        match self {
            Test::Range(lo, hi) => (lo..=hi).contains(&x),
            Test::NonNegative => x >= 0.0,
            Test::Positive(max) => x > 0.0 && x <= max,
            Test::Below(below) => (0.0..below).contains(&x),
        }
    }

    pub(crate) fn text(self) -> String {
        match self {
            Test::Range(lo, hi) => format!("{lo}..={hi}"),
            Test::NonNegative => ">= 0".into(),
            Test::Positive(max) => format!("0 < r <= {max}"),
            Test::Below(below) => format!("0 <= p < {below}"),
        }
    }

    /// The number given for `key` (or `default`), finite and passing the test.
    pub(crate) fn read(
        self,
        key: &'static str,
        value: Option<f64>,
        default: f64,
        f: &Fields<'_>,
    ) -> Result<f64, ConfigError> {
        f.number(key, value, default, |x| self.holds(x), &self.text())
    }
}

fn number(given: Option<&Given>) -> Option<f64> {
    match given {
        Some(Given::Number(x)) => Some(*x),
        _ => None,
    }
}

fn unrecord_real(value: Recorded) -> Result<f64, String> {
    match value {
        Recorded::Real(v) => Ok(v),
        other => Err(wrong(&other, Encoding::Real)),
    }
}

/// A finite number that passes a test.
pub(crate) struct Real(pub Test);

impl Codec for Real {
    type Field = f64;
    fn kind(&self) -> Kind {
        Kind::Number
    }
    fn show(&self, value: &f64) -> String {
        show_f64(*value)
    }
    fn allowed(&self) -> String {
        self.0.text()
    }
    fn encoding(&self) -> Encoding {
        Encoding::Real
    }
    fn describe_record(&self) -> String {
        "f64".into()
    }
    fn record(&self, value: &f64) -> Result<Recorded, String> {
        Ok(Recorded::Real(*value))
    }
    fn unrecord(&self, value: Recorded) -> Result<f64, String> {
        unrecord_real(value)
    }
}

impl Read for Real {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &f64,
        f: &Fields<'_>,
    ) -> Result<f64, ConfigError> {
        self.0.read(key, number(given), *default, f)
    }
}

/// A number that passes a test, or none when the key is left out (`none` says what that means).
pub(crate) struct MaybeReal {
    pub test: Test,
    pub none: &'static str,
}

impl Codec for MaybeReal {
    type Field = Option<f64>;
    fn kind(&self) -> Kind {
        Kind::Number
    }
    fn show(&self, value: &Option<f64>) -> String {
        value.map_or_else(|| self.none.to_owned(), show_f64)
    }
    fn allowed(&self) -> String {
        format!("{} (leave it out for {})", self.test.text(), self.none)
    }
    fn encoding(&self) -> Encoding {
        Encoding::MaybeReal
    }
    fn describe_record(&self) -> String {
        format!("Option<f64> (none: {})", self.none)
    }
    fn record(&self, value: &Option<f64>) -> Result<Recorded, String> {
        Ok(Recorded::MaybeReal(*value))
    }
    fn unrecord(&self, value: Recorded) -> Result<Option<f64>, String> {
        match value {
            Recorded::MaybeReal(v) => Ok(v),
            other => Err(wrong(&other, Encoding::MaybeReal)),
        }
    }
}

impl Read for MaybeReal {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &Option<f64>,
        f: &Fields<'_>,
    ) -> Result<Option<f64>, ConfigError> {
        match number(given) {
            None => Ok(*default),
            Some(r) => f
                .number(key, Some(r), r, |x| self.test.holds(x), &self.allowed())
                .map(Some),
        }
    }
}

/// `true` or `false`.
pub(crate) struct Flag;

impl Codec for Flag {
    type Field = bool;
    fn kind(&self) -> Kind {
        Kind::Bool
    }
    fn show(&self, value: &bool) -> String {
        value.to_string()
    }
    fn allowed(&self) -> String {
        "true, false".into()
    }
    fn encoding(&self) -> Encoding {
        Encoding::Flag
    }
    fn describe_record(&self) -> String {
        "bool".into()
    }
    fn record(&self, value: &bool) -> Result<Recorded, String> {
        Ok(Recorded::Flag(*value))
    }
    fn unrecord(&self, value: Recorded) -> Result<bool, String> {
        match value {
            Recorded::Flag(v) => Ok(v),
            other => Err(wrong(&other, Encoding::Flag)),
        }
    }
}

impl Read for Flag {
    fn read(
        &self,
        _: &'static str,
        given: Option<&Given>,
        default: &bool,
        _: &Fields<'_>,
    ) -> Result<bool, ConfigError> {
        Ok(match given {
            Some(Given::Bool(b)) => *b,
            _ => *default,
        })
    }
}

/// One of the words, each naming a value of the model's enum; recorded by its position.
pub(crate) struct Words<T: 'static>(pub &'static [(&'static str, T)]);

impl<T: Copy + PartialEq + std::fmt::Debug + Sync + 'static> Codec for Words<T> {
    type Field = T;
    fn kind(&self) -> Kind {
        Kind::String
    }
    fn show(&self, value: &T) -> String {
        let word = self.0.iter().find(|(_, v)| v == value).map_or("", |w| w.0);
        format!("\"{word}\"")
    }
    fn allowed(&self) -> String {
        allowed_words(self.0)
    }
    fn encoding(&self) -> Encoding {
        Encoding::Byte
    }
    fn describe_record(&self) -> String {
        let each: Vec<String> = self
            .0
            .iter()
            .enumerate()
            .map(|(i, (w, _))| format!("{i} \"{w}\""))
            .collect();
        format!("u8: {}", each.join(", "))
    }
    fn record(&self, value: &T) -> Result<Recorded, String> {
        let i = self.0.iter().position(|(_, v)| v == value);
        i.map(|i| Recorded::Byte(i as u8))
            .ok_or_else(|| format!("{value:?}, which has no word"))
    }
    fn unrecord(&self, value: Recorded) -> Result<T, String> {
        match value {
            Recorded::Byte(i) => self
                .0
                .get(usize::from(i))
                .map(|(_, v)| *v)
                .ok_or_else(|| refused(i, format!("0..={}", self.0.len() - 1))),
            other => Err(wrong(&other, Encoding::Byte)),
        }
    }
}

impl<T: Copy + PartialEq + std::fmt::Debug + Sync + 'static> Read for Words<T> {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &T,
        f: &Fields<'_>,
    ) -> Result<T, ConfigError> {
        let word = match given {
            Some(Given::String(s)) => Some(s.as_str()),
            _ => None,
        };
        f.choice(key, word, *default, self.0)
    }
}

/// One of the numbers, each naming a value of the model's enum; recorded as the number.
pub(crate) struct Numbers<T: 'static>(pub &'static [(u8, T)]);

impl<T: Copy + PartialEq + std::fmt::Debug + Sync + 'static> Numbers<T> {
    fn list(&self) -> String {
        let each: Vec<String> = self.0.iter().map(|(n, _)| n.to_string()).collect();
        each.join(", ")
    }
}

impl<T: Copy + PartialEq + std::fmt::Debug + Sync + 'static> Codec for Numbers<T> {
    type Field = T;
    fn kind(&self) -> Kind {
        Kind::Integer
    }
    fn show(&self, value: &T) -> String {
        let n = self.0.iter().find(|(_, v)| v == value).map_or(0, |n| n.0);
        n.to_string()
    }
    fn allowed(&self) -> String {
        self.list()
    }
    fn encoding(&self) -> Encoding {
        Encoding::Byte
    }
    fn describe_record(&self) -> String {
        format!("u8: {}", self.list())
    }
    fn record(&self, value: &T) -> Result<Recorded, String> {
        let n = self.0.iter().find(|(_, v)| v == value);
        n.map(|n| Recorded::Byte(n.0))
            .ok_or_else(|| format!("{value:?}, which has no number"))
    }
    fn unrecord(&self, value: Recorded) -> Result<T, String> {
        match value {
            Recorded::Byte(n) => self
                .0
                .iter()
                .find(|(m, _)| *m == n)
                .map(|(_, v)| *v)
                .ok_or_else(|| refused(n, self.list())),
            other => Err(wrong(&other, Encoding::Byte)),
        }
    }
}

impl<T: Copy + PartialEq + std::fmt::Debug + Sync + 'static> Read for Numbers<T> {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &T,
        f: &Fields<'_>,
    ) -> Result<T, ConfigError> {
        let Some(n) = integer(given) else {
            return Ok(*default);
        };
        self.0
            .iter()
            .find(|(m, _)| i64::from(*m) == n)
            .map(|(_, v)| *v)
            .ok_or_else(|| ConfigError::NotAllowed {
                origin: f.origins.of(key),
                key: key.to_owned(),
                value: n.to_string(),
                allowed: self.list(),
            })
    }
}

/// The grid's obstacles as one of the keys that make them shows them: the density of
/// `grid.obstacles`, or the file of `grid.map`. The grid's rule reads both, with the grid's size.
pub(crate) enum Blocked {
    Density(Test),
    Map,
}

impl Codec for Blocked {
    type Field = Obstacles;
    fn kind(&self) -> Kind {
        match self {
            Blocked::Density(_) => Kind::Number,
            Blocked::Map => Kind::String,
        }
    }
    fn show(&self, value: &Obstacles) -> String {
        match (self, value) {
            (Blocked::Density(_), Obstacles::Random { density }) => show_f64(*density),
            (Blocked::Density(_), _) => show_f64(0.0),
            (Blocked::Map, Obstacles::Map { name, .. }) => format!("{name:?}"),
            (Blocked::Map, _) => "none".into(),
        }
    }
    fn allowed(&self) -> String {
        match self {
            Blocked::Density(test) => test.text(),
            Blocked::Map => "path to a MovingAI .map file, relative to the config file".into(),
        }
    }
    fn encoding(&self) -> Encoding {
        Encoding::Obstacles
    }
    fn describe_record(&self) -> String {
        "enum: 0 `None`; 1 `Random { density: f64 }`; 2 `Map { name: string, blocked: bytes }` \
         (`name` is `grid.map`; one bit per tile, row-major, bit i%8 of byte i/8, set = blocked)"
            .into()
    }
    fn record(&self, value: &Obstacles) -> Result<Recorded, String> {
        Ok(Recorded::Obstacles(value.clone()))
    }
    fn unrecord(&self, value: Recorded) -> Result<Obstacles, String> {
        match value {
            Recorded::Obstacles(o) => Ok(o),
            other => Err(wrong(&other, Encoding::Obstacles)),
        }
    }
}

/// An allocator's name: a built-in one, or one an executable registers (checked to be a
/// name here; that it is registered is the host's to say when the mission starts).
pub(crate) struct AllocatorName;

impl Codec for AllocatorName {
    type Field = Allocator;
    fn kind(&self) -> Kind {
        Kind::String
    }
    fn show(&self, value: &Allocator) -> String {
        format!("\"{}\"", value.name())
    }
    fn allowed(&self) -> String {
        let each: Vec<String> = Allocator::BUILT_IN
            .iter()
            .map(|a| format!("\"{}\"", a.name()))
            .collect();
        format!("{}, or the name of a registered allocator", each.join(", "))
    }
    fn encoding(&self) -> Encoding {
        Encoding::Text
    }
    fn describe_record(&self) -> String {
        "string: the allocator's name".into()
    }
    fn record(&self, value: &Allocator) -> Result<Recorded, String> {
        Ok(Recorded::Text(value.name().to_owned()))
    }
    fn unrecord(&self, value: Recorded) -> Result<Allocator, String> {
        match value {
            Recorded::Text(name) if allocator_name_ok(&name) => Ok(Allocator::from_name(&name)),
            Recorded::Text(name) => Err(refused(format!("{name:?}"), "an allocator's name")),
            other => Err(wrong(&other, Encoding::Text)),
        }
    }
}

impl Read for AllocatorName {
    fn read(
        &self,
        key: &'static str,
        given: Option<&Given>,
        default: &Allocator,
        f: &Fields<'_>,
    ) -> Result<Allocator, ConfigError> {
        match given {
            None => Ok(default.clone()),
            Some(Given::String(s)) if allocator_name_ok(s) => Ok(Allocator::from_name(s)),
            Some(Given::String(s)) => Err(f.out_of_range(key, format!("{s:?}"), self.allowed())),
            // The schema checked the kind: only strings reach here.
            Some(other) => Err(f.out_of_range(key, format!("{other:?}"), self.allowed())),
        }
    }
}
