//! The declaration of every environment option: name, kind, default, unit, valid range, one-line
//! doc and whether it is drawn per episode. [`crate::env::EnvConfig`], its `Default`, the range
//! checks of its `validate`, the bindings' conversion both ways and the Python signature and
//! docs are all derived from the one table in `env.rs` (the `env_options!` invocation).
//!
//! Naming: an option is named after the quantity it sets. A per-episode option (`per_episode`)
//! of kind [`Kind::Range`] takes a number (that value in every episode) or `(lo, hi)` (drawn
//! uniformly at every reset); `*_noise` and `anchor_error` are half-widths or standard
//! deviations of draws.

use crate::closed_loop::DisturbanceKind;
use crate::env::{ActionMode, BaseKind, Range, Task};
use crate::error::{Error, Result};
use crate::plant::PlantKind;
use crate::{Vec2, Vec3};

/// What values an option takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// One of the names.
    Choice(&'static [&'static str]),
    /// A number.
    Number,
    /// A whole number (an integral float such as `8.0` counts as one).
    Integer,
    /// `true` or `false`.
    Bool,
    /// Three numbers (one number: the same for all three).
    Triple,
    /// Two numbers (one number: the same for both).
    Pair,
    /// A range `(lo, hi)` sampled uniformly (one number: that value).
    Range,
    /// Rows `[t, x, y, φ]` (an array or a CSV path).
    Rows,
    /// Four points `(x, y)`, one per cable in the cables' order (8 numbers).
    Points,
}

impl Kind {
    /// The kind's name as the bindings export it.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Choice(_) => "choice",
            Kind::Number => "number",
            Kind::Integer => "integer",
            Kind::Bool => "bool",
            Kind::Triple => "triple",
            Kind::Pair => "pair",
            Kind::Range => "range",
            Kind::Rows => "rows",
            Kind::Points => "points",
        }
    }
}

/// The valid values of a number (each entry of a triple, pair or range): `lo` to `hi`, each end
/// open or closed. An open infinite end means finite; a closed `hi = ∞` allows ∞.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
    /// Whether `hi` itself is excluded.
    pub hi_open: bool,
}

impl Bounds {
    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Bounds {
            lo,
            hi,
            lo_open: false,
            hi_open: false,
        }
    }

    /// `(lo, hi]`.
    pub const fn left_open(lo: f64, hi: f64) -> Self {
        Bounds {
            lo,
            hi,
            lo_open: true,
            hi_open: false,
        }
    }

    /// `[lo, hi)`.
    pub const fn right_open(lo: f64, hi: f64) -> Self {
        Bounds {
            lo,
            hi,
            lo_open: false,
            hi_open: true,
        }
    }

    /// `(lo, hi)`.
    pub const fn open(lo: f64, hi: f64) -> Self {
        Bounds {
            lo,
            hi,
            lo_open: true,
            hi_open: true,
        }
    }

    /// Any finite number.
    pub const FINITE: Bounds = Bounds::open(f64::NEG_INFINITY, f64::INFINITY);
    /// A finite number ≥ 0.
    pub const NON_NEGATIVE: Bounds = Bounds {
        lo: 0.0,
        hi: f64::INFINITY,
        lo_open: false,
        hi_open: true,
    };
    /// A finite number > 0.
    pub const POSITIVE: Bounds = Bounds::open(0.0, f64::INFINITY);

    /// Whether `v` is valid.
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let below = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        !v.is_nan() && above && below
    }

    /// What a valid value is, for error messages, its numbers written as the environment's
    /// Arguments table writes them (`cablegym.option_docs`): `"a number in [0, 1e4]"`.
    pub fn describe(&self) -> String {
        match (self.lo, self.hi, self.hi_open) {
            (lo, hi, true) if lo == f64::NEG_INFINITY && hi == f64::INFINITY => {
                "a finite number".into()
            }
            (lo, hi, true) if lo == 0.0 && hi == f64::INFINITY => {
                format!(
                    "a finite number {} 0",
                    if self.lo_open { ">" } else { ">=" }
                )
            }
            (lo, hi, _) => format!(
                "a number in {}{}, {}{}",
                if self.lo_open { "(" } else { "[" },
                compact(lo),
                compact(hi),
                if self.hi_open { ")" } else { "]" }
            ),
        }
    }

    /// What a valid whole number is, for error messages: `"an integer in [0, 32]"`.
    pub fn describe_integer(&self) -> String {
        let lo = if self.lo_open {
            self.lo.floor() + 1.0
        } else {
            self.lo.ceil()
        };
        let hi = if self.hi_open {
            self.hi.ceil() - 1.0
        } else {
            self.hi.floor()
        };
        format!("an integer in [{lo}, {hi}]")
    }

    /// `Ok(v)` when valid, else an error naming `field`.
    pub fn check(&self, field: &str, v: f64) -> Result<f64> {
        if self.contains(v) {
            Ok(v)
        } else {
            Err(Error::invalid(
                field,
                crate::error::number(v),
                &self.describe(),
            ))
        }
    }
}

/// `x` as the Arguments table writes it (`cablegym.option_docs._number`): 0, 0.05, 60, 1e4, 1e-5.
fn compact(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// An option's value, as the bindings pass it in and get it out.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A name.
    Str(String),
    /// One number.
    Number(f64),
    /// A whole number (what an [`Kind::Integer`] option's value is read back as).
    Integer(u64),
    /// A boolean.
    Bool(bool),
    /// Several numbers.
    Numbers(Vec<f64>),
}

/// The declaration of one option.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptionSpec {
    /// The keyword users pass.
    pub name: &'static str,
    /// What values it takes.
    pub kind: Kind,
    /// Its unit (`""` for none; one per entry of a triple, comma-separated, where they differ).
    pub unit: &'static str,
    /// The valid values of each number, if it is numeric (other constraints, between options,
    /// are checked by [`crate::env::EnvConfig::validate`] and stated in `doc`).
    pub bounds: Option<Bounds>,
    /// Whether it is drawn anew at every reset.
    pub per_episode: bool,
    /// Whether its default is "none given" (`None` in Python): the option's value then follows
    /// from the others, as `doc` says.
    pub none_default: bool,
    /// One line of documentation.
    pub doc: &'static str,
}

/// Old option names kept as aliases: `(old, new)`. The bindings accept them with a
/// `DeprecationWarning`.
pub const DEPRECATED_ALIASES: &[(&str, &str)] = &[
    ("mass_range", "mass"),
    ("inertia_range", "inertia"),
    ("friction_range", "viscous_friction"),
];

/// The option called `name` (not an alias).
pub fn spec(name: &str) -> Option<&'static OptionSpec> {
    crate::env::OPTIONS.iter().find(|s| s.name == name)
}

/// The type of a field declared in the option table: conversion from and to [`Value`] and the
/// check of its numbers against [`Bounds`].
pub trait OptionField: Sized {
    /// The field's value.
    fn to_value(&self) -> Value;
    /// A field from `v`; `name` is the option's, for errors.
    fn from_value(name: &str, v: Value) -> Result<Self>;
    /// Checks every number against `bounds`.
    fn check(&self, _name: &str, _bounds: &Bounds) -> Result<()> {
        Ok(())
    }
}

fn wrong(name: &str, v: &Value, expected: &str) -> Error {
    Error::invalid(name, format!("{v:?}"), expected)
}

fn numbers<const N: usize>(name: &str, v: Value) -> Result<[f64; N]> {
    match v {
        Value::Number(x) => Ok([x; N]),
        Value::Numbers(xs) => xs
            .as_slice()
            .try_into()
            .map_err(|_| Error::shape(name, format!("{} values", xs.len()), format!("{N} values"))),
        other => Err(wrong(name, &other, &format!("a number or {N} numbers"))),
    }
}

impl OptionField for f64 {
    fn to_value(&self) -> Value {
        Value::Number(*self)
    }
    fn from_value(name: &str, v: Value) -> Result<Self> {
        match v {
            Value::Number(x) => Ok(x),
            other => Err(wrong(name, &other, "a number")),
        }
    }
    fn check(&self, name: &str, bounds: &Bounds) -> Result<()> {
        bounds.check(name, *self).map(drop)
    }
}

impl OptionField for usize {
    fn to_value(&self) -> Value {
        Value::Integer(*self as u64)
    }
    fn from_value(name: &str, v: Value) -> Result<Self> {
        let expected = || {
            spec(name)
                .and_then(|s| s.bounds)
                .map_or_else(|| "an integer >= 0".to_string(), |b| b.describe_integer())
        };
        match v {
            Value::Integer(n) => {
                usize::try_from(n).map_err(|_| Error::invalid(name, n, &expected()))
            }
            // Whole and small enough that the bounds check sees the value itself.
            Value::Number(x) if x >= 0.0 && x.fract() == 0.0 && x <= f64::from(u32::MAX) => {
                Ok(x as usize)
            }
            Value::Number(x) => Err(Error::invalid(name, x, &expected())),
            other => Err(wrong(name, &other, "an integer")),
        }
    }
    fn check(&self, name: &str, bounds: &Bounds) -> Result<()> {
        if bounds.contains(*self as f64) {
            Ok(())
        } else {
            Err(Error::invalid(name, *self, &bounds.describe_integer()))
        }
    }
}

impl OptionField for bool {
    fn to_value(&self) -> Value {
        Value::Bool(*self)
    }
    fn from_value(name: &str, v: Value) -> Result<Self> {
        match v {
            Value::Bool(b) => Ok(b),
            other => Err(wrong(name, &other, "true or false")),
        }
    }
}

impl OptionField for Vec3 {
    fn to_value(&self) -> Value {
        Value::Numbers(self.as_slice().to_vec())
    }
    fn from_value(name: &str, v: Value) -> Result<Self> {
        numbers::<3>(name, v).map(Vec3::from)
    }
    fn check(&self, name: &str, bounds: &Bounds) -> Result<()> {
        self.iter()
            .try_for_each(|v| bounds.check(name, *v).map(drop))
    }
}

impl OptionField for (f64, f64) {
    fn to_value(&self) -> Value {
        Value::Numbers(vec![self.0, self.1])
    }
    fn from_value(name: &str, v: Value) -> Result<Self> {
        numbers::<2>(name, v).map(|[a, b]| (a, b))
    }
    fn check(&self, name: &str, bounds: &Bounds) -> Result<()> {
        bounds.check(name, self.0)?;
        bounds.check(name, self.1).map(drop)
    }
}

impl OptionField for Range {
    fn to_value(&self) -> Value {
        Value::Numbers(vec![self.lo, self.hi])
    }
    fn from_value(name: &str, v: Value) -> Result<Self> {
        numbers::<2>(name, v).map(|[lo, hi]| Range { lo, hi })
    }
    fn check(&self, name: &str, bounds: &Bounds) -> Result<()> {
        bounds.check(name, self.lo)?;
        bounds.check(name, self.hi)?;
        if self.hi < self.lo {
            return Err(Error::invalid(
                name,
                format!("({}, {})", self.lo, self.hi),
                "lo <= hi",
            ));
        }
        Ok(())
    }
}

impl OptionField for [Vec2; 4] {
    fn to_value(&self) -> Value {
        Value::Numbers(self.iter().flat_map(|p| [p.x, p.y]).collect())
    }
    fn from_value(name: &str, v: Value) -> Result<Self> {
        match v {
            Value::Numbers(xs) if xs.len() == 8 => {
                Ok(std::array::from_fn(|i| Vec2::new(xs[2 * i], xs[2 * i + 1])))
            }
            Value::Numbers(xs) => Err(Error::shape(
                name,
                format!("{} numbers", xs.len()),
                "4 points (x, y), 8 numbers",
            )),
            other => Err(wrong(name, &other, "4 points (x, y)")),
        }
    }
    /// Names the point whose coordinate is out of bounds: `anchors[3]`.
    fn check(&self, name: &str, bounds: &Bounds) -> Result<()> {
        self.iter().enumerate().try_for_each(|(i, p)| {
            let point = format!("{name}[{i}]");
            bounds.check(&point, p.x)?;
            bounds.check(&point, p.y).map(drop)
        })
    }
}

/// [`OptionField`] for an enum of names whose variants are in the order of its `NAMES`.
macro_rules! choice_field {
    ($($t:ty),*) => {$(
        impl OptionField for $t {
            fn to_value(&self) -> Value {
                Value::Str(<$t>::NAMES[*self as usize].to_string())
            }
            fn from_value(name: &str, v: Value) -> Result<Self> {
                match v {
                    Value::Str(s) => <$t>::parse(&s),
                    other => Err(wrong(name, &other, "a name")),
                }
            }
        }
    )*};
}

choice_field!(PlantKind, BaseKind, ActionMode, DisturbanceKind);

impl OptionField for Task {
    fn to_value(&self) -> Value {
        Value::Str(
            match self {
                Task::Seed(e) => e.name(),
                Task::Random => "random",
                Task::Custom(_) => "custom",
            }
            .to_string(),
        )
    }
    /// `"custom"` needs its waypoints: [`Task::parse`] them with the name instead.
    fn from_value(name: &str, v: Value) -> Result<Self> {
        match v {
            Value::Str(s) => Task::parse(&s, None),
            other => Err(wrong(name, &other, "a name")),
        }
    }
}

/// Declares the environment's options: the struct `EnvConfig` (one field per option with a
/// field), its `Default`, the table `OPTIONS`, by-name access (`get`, `set`) and the range checks
/// (`check_bounds`). An entry without `=> field` is an option the struct holds elsewhere.
macro_rules! env_options {
    ($(
        $name:literal $(=> $field:ident: $ty:ty = $default:expr;)? {
            kind: $kind:expr,
            unit: $unit:literal,
            bounds: $bounds:expr,
            per_episode: $per:literal,
            none_default: $none:literal,
            doc: $doc:literal $(,)?
        }
    )*) => {
        /// Every setting of the environment, one field per option of [`OPTIONS`] (which gives
        /// each one's unit, default and valid range); each field's doc ends with its option's
        /// name, unit and default.
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct EnvConfig {
            $($(
                #[doc = concat!(
                    $doc, " (`", $name, "`; unit: ", $unit, "; default: `", stringify!($default), "`)"
                )]
                pub $field: $ty,
            )?)*
        }

        impl Default for EnvConfig {
            fn default() -> Self {
                EnvConfig { $($($field: $default,)?)* }
            }
        }

        /// The declaration of every option, in the order of the Python signature.
        pub const OPTIONS: &[$crate::options::OptionSpec] = &[$(
            $crate::options::OptionSpec {
                name: $name,
                kind: $kind,
                unit: $unit,
                bounds: $bounds,
                per_episode: $per,
                none_default: $none,
                doc: $doc,
            },
        )*];

        impl EnvConfig {
            /// The value of the option `name` (`None` for one the struct does not hold as a
            /// field, or an unknown name).
            pub fn get(&self, name: &str) -> Option<$crate::options::Value> {
                use $crate::options::OptionField;
                match name {
                    $($(stringify!($field) => Some(self.$field.to_value()),)?)*
                    _ => None,
                }
            }

            /// Sets the option `name` to `v` (not checked against its bounds: see `validate`).
            pub fn set(&mut self, name: &str, v: $crate::options::Value) -> $crate::Result<()> {
                use $crate::options::OptionField;
                match name {
                    $($(stringify!($field) => self.$field = <$ty>::from_value(name, v)?,)?)*
                    // An option without a field of its own: the task holds the waypoints.
                    "reference" => {
                        return Err($crate::Error::invalid(
                            "reference",
                            "a value for set",
                            "no value of its own: set task to Task::Custom(waypoints)",
                        ))
                    }
                    _ => {
                        return Err($crate::Error::unknown(
                            "option",
                            name,
                            &OPTIONS.iter().map(|s| s.name).collect::<Vec<_>>(),
                        ))
                    }
                }
                Ok(())
            }

            /// Checks every field against its option's bounds, in table order.
            fn check_bounds(&self) -> $crate::Result<()> {
                use $crate::options::OptionField;
                $($(
                    if let Some(b) = &$bounds {
                        self.$field.check($name, b)?;
                    }
                )?)*
                Ok(())
            }
        }
    };
}

pub(crate) use env_options;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{EnvConfig, OPTIONS};

    #[test]
    fn every_field_option_round_trips_its_default() {
        let d = EnvConfig::default();
        for s in OPTIONS {
            if let Some(v) = d.get(s.name) {
                let mut c = EnvConfig::default();
                c.set(s.name, v).unwrap();
                assert_eq!(c, d, "{}", s.name);
            } else {
                assert_eq!(s.kind, Kind::Rows, "{} has no field", s.name);
            }
        }
    }

    #[test]
    fn docs_are_one_table_cell() {
        for s in OPTIONS {
            assert!(!s.doc.contains('|') && !s.doc.contains('\n'), "{}", s.name);
            assert!(!s.doc.ends_with('.'), "{}", s.name);
        }
    }

    #[test]
    fn names_are_unique_and_aliases_name_options() {
        for (i, s) in OPTIONS.iter().enumerate() {
            assert!(OPTIONS[..i].iter().all(|t| t.name != s.name), "{}", s.name);
        }
        for (old, new) in DEPRECATED_ALIASES {
            assert!(spec(old).is_none() && spec(new).is_some(), "{old} -> {new}");
        }
    }

    #[test]
    fn defaults_are_within_bounds_and_valid() {
        EnvConfig::default().validate().unwrap();
        let d = EnvConfig::default();
        for s in OPTIONS {
            if let (Some(b), Some(Value::Number(x))) = (s.bounds, d.get(s.name)) {
                assert!(b.contains(x), "{}", s.name);
            }
        }
    }

    #[test]
    fn bounds_describe_themselves() {
        assert_eq!(Bounds::FINITE.describe(), "a finite number");
        assert_eq!(Bounds::POSITIVE.describe(), "a finite number > 0");
        assert_eq!(Bounds::NON_NEGATIVE.describe(), "a finite number >= 0");
        assert_eq!(Bounds::closed(0.0, 1e4).describe(), "a number in [0, 1e4]");
        assert_eq!(
            Bounds::left_open(0.0, 1e6).describe(),
            "a number in (0, 1e6]"
        );
        assert_eq!(Bounds::open(0.0, 60.0).describe(), "a number in (0, 60)");
        assert_eq!(
            Bounds::closed(1e-5, 0.1).describe(),
            "a number in [1e-5, 0.1]"
        );
        assert_eq!(
            Bounds::closed(0.1, 7.5).describe(),
            "a number in [0.1, 7.5]"
        );
        assert!(Bounds::left_open(0.0, f64::INFINITY).contains(f64::INFINITY));
        assert!(!Bounds::POSITIVE.contains(f64::INFINITY));
        assert!(!Bounds::FINITE.contains(f64::NAN));
    }

    #[test]
    fn an_integer_option_takes_whole_numbers_within_its_bounds() {
        let mut c = EnvConfig::default();
        c.set("history_length", Value::Number(8.0)).unwrap();
        assert_eq!(c.history_length, 8);
        assert_eq!(c.get("history_length"), Some(Value::Integer(8)));
        c.validate().unwrap();
        for bad in [2.5, -1.0, f64::NAN, f64::INFINITY] {
            let e = c.set("history_length", Value::Number(bad)).unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("invalid history_length = {bad}: expected an integer in [0, 32]")
            );
        }
        c.set("history_length", Value::Number(33.0)).unwrap();
        let e = c.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid history_length = 33: expected an integer in [0, 32]"
        );
    }

    #[test]
    fn a_scalar_fills_every_entry_and_a_wrong_count_is_a_shape_error() {
        let mut c = EnvConfig::default();
        c.set("workspace", Value::Number(0.5)).unwrap();
        assert_eq!(c.workspace, Vec3::repeat(0.5));
        c.set("mass", Value::Number(3.0)).unwrap();
        assert_eq!(c.mass, Range::point(3.0));
        let e = c
            .set("mass", Value::Numbers(vec![1.0, 2.0, 3.0]))
            .unwrap_err();
        assert!(matches!(e, Error::InvalidShape { .. }), "{e}");
        assert!(matches!(
            c.set("no_such", Value::Number(1.0)),
            Err(Error::UnknownChoice { .. })
        ));
    }
}
