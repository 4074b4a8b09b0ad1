//! The variable table: one list that drives get/set dispatch, range checks and the
//! generated `modelDescription.xml`, units included.

use crate::{Error, Standard};

/// FMI causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set before or during the run; `initial="exact"`.
    Parameter,
    /// Set by the importer at every communication point.
    Input,
    /// Computed by the FMU.
    Output,
}

impl Causality {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

/// FMI variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialisation.
    Fixed,
    /// May change between steps (parameters only).
    Tunable,
    /// Changes only at communication points.
    Discrete,
    /// Real-valued signal.
    Continuous,
}

impl Variability {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// The valid values of a Real variable, checked on every set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Valid {
    /// Anything, NaN and ±inf included (e.g. lidar ranges: non-finite means no return).
    Any,
    /// Any finite value.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// Finite and < 0.
    Negative,
    /// Finite and in `[min, max]`.
    Closed(f64, f64),
}

impl Valid {
    /// True when `v` is valid.
    pub fn accepts(self, v: f64) -> bool {
        match self {
            Valid::Any => true,
            Valid::Finite => v.is_finite(),
            Valid::Positive => v.is_finite() && v > 0.0,
            Valid::NonNegative => v.is_finite() && v >= 0.0,
            Valid::Negative => v.is_finite() && v < 0.0,
            Valid::Closed(a, b) => v.is_finite() && v >= a && v <= b,
        }
    }

    /// The range in words, for error messages.
    pub fn describe(self) -> String {
        match self {
            Valid::Any => "any value".into(),
            Valid::Finite => "finite".into(),
            Valid::Positive => "> 0".into(),
            Valid::NonNegative => ">= 0".into(),
            Valid::Negative => "< 0".into(),
            Valid::Closed(a, b) => format!("[{a}, {b}]"),
        }
    }

    /// `(min, max)` for the XML, as outer bounds of the valid set.
    pub fn bounds(self) -> (Option<f64>, Option<f64>) {
        match self {
            Valid::Any | Valid::Finite => (None, None),
            Valid::Positive | Valid::NonNegative => (Some(0.0), None),
            Valid::Negative => (None, Some(0.0)),
            Valid::Closed(a, b) => (Some(a), Some(b)),
        }
    }
}

/// Type, start value and slot of a variable.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// `Real`: unit, start, valid set; `slot` indexes [`Store::reals`].
    Real {
        /// Unit name, declared in `<UnitDefinitions>`.
        unit: Option<&'static str>,
        /// Start value (inputs and parameters).
        start: Option<f64>,
        /// Valid values.
        valid: Valid,
        /// Index into the store.
        slot: usize,
    },
    /// `Integer`, valid in `[min, max]`.
    Integer {
        /// Start value.
        start: Option<i32>,
        /// Inclusive bounds.
        range: Option<(i32, i32)>,
        /// Index into the store.
        slot: usize,
    },
    /// `Boolean`.
    Boolean {
        /// Start value.
        start: Option<bool>,
        /// Index into the store.
        slot: usize,
    },
    /// `String`.
    String {
        /// Start value.
        start: Option<String>,
        /// Index into the store.
        slot: usize,
    },
}

impl Kind {
    /// The variable's index into its type's column of the [`Store`].
    pub fn slot(&self) -> usize {
        match self {
            Kind::Real { slot, .. }
            | Kind::Integer { slot, .. }
            | Kind::Boolean { slot, .. }
            | Kind::String { slot, .. } => *slot,
        }
    }

    /// The FMI 2.0 type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            Kind::Real { .. } => "Real",
            Kind::Integer { .. } => "Integer",
            Kind::Boolean { .. } => "Boolean",
            Kind::String { .. } => "String",
        }
    }

    /// The type name in `standard`: FMI 3.0 calls a `Real` `Float64` and an `Integer`
    /// `Int32`.
    pub fn type_name_in(&self, standard: Standard) -> &'static str {
        type_name_in(self.type_name(), standard)
    }
}

/// An FMI 2.0 type name as `standard` spells it.
pub fn type_name_in(fmi2_name: &'static str, standard: Standard) -> &'static str {
    let fmi3 = match fmi2_name {
        "Real" => "Float64",
        "Integer" => "Int32",
        name => name,
    };
    standard.pick(fmi2_name, fmi3)
}

/// A scalar's place in a 1-D array variable. FMI 2.0 declares each element as its own
/// scalar `name[1]`…`name[len]`; FMI 3.0 declares the array as one variable `name`, with
/// the value reference of its first element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Element {
    /// 0-based position in the array.
    pub index: u32,
    /// Number of elements.
    pub len: u32,
}

/// One scalar variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Name, structured naming convention (`lidar.range[3]`).
    pub name: String,
    /// Value reference: the variable's index in the table.
    pub vr: u32,
    /// Human description; carries the unit in words where useful.
    pub description: String,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Type, start and storage.
    pub kind: Kind,
    /// Set for an element of an array variable.
    pub element: Option<Element>,
}

impl Variable {
    /// The name of the array this variable is an element of (`lidar.range` for
    /// `lidar.range[3]`), or its own name.
    pub fn array_name(&self) -> &str {
        match self.element {
            Some(_) => self
                .name
                .rsplit_once('[')
                .map_or(&self.name, |(base, _)| base),
            None => &self.name,
        }
    }
}

/// Slot of a Real variable in the [`Store`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RealRef(pub usize);
/// Slot of an Integer variable in the [`Store`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IntRef(pub usize);
/// Slot of a Boolean variable in the [`Store`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoolRef(pub usize);
/// Slot of a String variable in the [`Store`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StrRef(pub usize);

/// The values of all variables of one instance, by type.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Store {
    /// Real values.
    pub reals: Vec<f64>,
    /// Integer values.
    pub integers: Vec<i32>,
    /// Boolean values.
    pub booleans: Vec<bool>,
    /// String values.
    pub strings: Vec<String>,
}

/// A get and a set of one type's column of the [`Store`], by its slot type.
macro_rules! column_access {
    ($($get:ident, $set:ident, $slot:ty, $t:ty, $column:ident;)*) => {
        impl Store {
            $(
                #[doc = concat!("The value in `", stringify!($column), "` at `r`.")]
                #[inline]
                pub fn $get(&self, r: $slot) -> $t {
                    self.$column[r.0]
                }
                #[doc = concat!("Sets the value in `", stringify!($column), "` at `r`.")]
                #[inline]
                pub fn $set(&mut self, r: $slot, v: $t) {
                    self.$column[r.0] = v;
                }
            )*
        }
    };
}

column_access! {
    real, set_real, RealRef, f64, reals;
    integer, set_integer, IntRef, i32, integers;
    boolean, set_boolean, BoolRef, bool, booleans;
}

impl Store {
    /// A String value.
    pub fn string(&self, r: StrRef) -> &str {
        &self.strings[r.0]
    }
    /// `n` consecutive Real values starting at `first` (e.g. a lidar scan).
    #[inline]
    pub fn real_slice(&self, first: RealRef, n: usize) -> &[f64] {
        &self.reals[first.0..first.0 + n]
    }
}

/// Builds a variable table. Value references are assigned in order of declaration.
#[derive(Clone, Debug, Default)]
pub struct TableBuilder {
    vars: Vec<Variable>,
    counts: [usize; 4],
}

impl TableBuilder {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    fn push(
        &mut self,
        name: &str,
        description: &str,
        causality: Causality,
        variability: Variability,
        kind: Kind,
    ) {
        assert!(
            self.vars.iter().all(|v| v.name != name),
            "duplicate variable name {name}"
        );
        let vr = self.vars.len() as u32;
        self.vars.push(Variable {
            name: name.into(),
            vr,
            description: description.into(),
            causality,
            variability,
            kind,
            element: None,
        });
    }

    /// Marks the last `len` variables as the elements of one array, in order.
    fn mark_array(&mut self, len: usize) {
        let n = self.vars.len();
        for (i, v) in self.vars[n - len..].iter_mut().enumerate() {
            v.element = Some(Element {
                index: i as u32,
                len: len as u32,
            });
        }
    }

    fn slot(&mut self, i: usize) -> usize {
        self.counts[i] += 1;
        self.counts[i] - 1
    }

    /// A Real input with a start value; every value is accepted (`Valid::Any`) or checked.
    pub fn real_input(
        &mut self,
        name: &str,
        unit: Option<&'static str>,
        start: f64,
        valid: Valid,
        description: &str,
    ) -> RealRef {
        let slot = self.slot(0);
        let kind = Kind::Real {
            unit,
            start: Some(start),
            valid,
            slot,
        };
        self.push(
            name,
            description,
            Causality::Input,
            Variability::Continuous,
            kind,
        );
        RealRef(slot)
    }

    /// A Real input array of `len` ≥ 1 elements `name[1]`…`name[len]`, in consecutive
    /// value references and store slots; returns the first slot.
    pub fn real_input_array(
        &mut self,
        name: &str,
        len: usize,
        unit: Option<&'static str>,
        start: f64,
        valid: Valid,
        description: &str,
    ) -> RealRef {
        self.array(name, len, |t, element| {
            t.real_input(element, unit, start, valid, description)
        })
    }

    /// A Real output array of `len` ≥ 1 elements `name[1]`…`name[len]`, in consecutive
    /// value references and store slots; returns the first slot.
    pub fn real_output_array(
        &mut self,
        name: &str,
        len: usize,
        unit: Option<&'static str>,
        description: &str,
    ) -> RealRef {
        self.array(name, len, |t, element| {
            t.real_output(element, unit, description)
        })
    }

    /// Declares the elements `name[1]`…`name[len]` with `element` and marks them as one
    /// array; returns the first element's slot.
    fn array(
        &mut self,
        name: &str,
        len: usize,
        mut element: impl FnMut(&mut Self, &str) -> RealRef,
    ) -> RealRef {
        assert!(len >= 1, "array {name} has no elements");
        let first = element(self, &format!("{name}[1]"));
        for i in 2..=len {
            element(self, &format!("{name}[{i}]"));
        }
        self.mark_array(len);
        first
    }

    /// A Real parameter, checked against `valid` on every set.
    pub fn real_parameter(
        &mut self,
        name: &str,
        unit: Option<&'static str>,
        start: f64,
        valid: Valid,
        variability: Variability,
        description: &str,
    ) -> RealRef {
        assert!(
            valid.accepts(start),
            "start of {name} outside its valid range"
        );
        let slot = self.slot(0);
        let kind = Kind::Real {
            unit,
            start: Some(start),
            valid,
            slot,
        };
        self.push(name, description, Causality::Parameter, variability, kind);
        RealRef(slot)
    }

    /// A Real output (`initial="calculated"`, initially 0 until the model writes it).
    pub fn real_output(
        &mut self,
        name: &str,
        unit: Option<&'static str>,
        description: &str,
    ) -> RealRef {
        let slot = self.slot(0);
        let kind = Kind::Real {
            unit,
            start: None,
            valid: Valid::Any,
            slot,
        };
        self.push(
            name,
            description,
            Causality::Output,
            Variability::Continuous,
            kind,
        );
        RealRef(slot)
    }

    /// An Integer parameter in `[min, max]`.
    pub fn integer_parameter(
        &mut self,
        name: &str,
        start: i32,
        range: (i32, i32),
        variability: Variability,
        description: &str,
    ) -> IntRef {
        let slot = self.slot(1);
        let kind = Kind::Integer {
            start: Some(start),
            range: Some(range),
            slot,
        };
        self.push(name, description, Causality::Parameter, variability, kind);
        IntRef(slot)
    }

    /// An Integer output.
    pub fn integer_output(&mut self, name: &str, description: &str) -> IntRef {
        let slot = self.slot(1);
        let kind = Kind::Integer {
            start: None,
            range: None,
            slot,
        };
        self.push(
            name,
            description,
            Causality::Output,
            Variability::Discrete,
            kind,
        );
        IntRef(slot)
    }

    /// A Boolean parameter.
    pub fn boolean_parameter(
        &mut self,
        name: &str,
        start: bool,
        variability: Variability,
        description: &str,
    ) -> BoolRef {
        let slot = self.slot(2);
        let kind = Kind::Boolean {
            start: Some(start),
            slot,
        };
        self.push(name, description, Causality::Parameter, variability, kind);
        BoolRef(slot)
    }

    /// A Boolean input.
    pub fn boolean_input(&mut self, name: &str, start: bool, description: &str) -> BoolRef {
        let slot = self.slot(2);
        let kind = Kind::Boolean {
            start: Some(start),
            slot,
        };
        self.push(
            name,
            description,
            Causality::Input,
            Variability::Discrete,
            kind,
        );
        BoolRef(slot)
    }

    /// A Boolean output.
    pub fn boolean_output(&mut self, name: &str, description: &str) -> BoolRef {
        let slot = self.slot(2);
        let kind = Kind::Boolean { start: None, slot };
        self.push(
            name,
            description,
            Causality::Output,
            Variability::Discrete,
            kind,
        );
        BoolRef(slot)
    }

    /// A String parameter.
    pub fn string_parameter(
        &mut self,
        name: &str,
        start: &str,
        variability: Variability,
        description: &str,
    ) -> StrRef {
        let slot = self.slot(3);
        let kind = Kind::String {
            start: Some(start.into()),
            slot,
        };
        self.push(name, description, Causality::Parameter, variability, kind);
        StrRef(slot)
    }

    /// The number of variables declared so far: the next value reference.
    pub fn len(&self) -> usize {
        self.vars.len()
    }

    /// True before the first declaration.
    pub fn is_empty(&self) -> bool {
        self.vars.is_empty()
    }

    /// The finished list of variables.
    pub fn finish(self) -> Vec<Variable> {
        self.vars
    }
}

/// The store of a fresh instance: every variable at its start value (0, false or "" without one).
pub fn initial_store(vars: &[Variable]) -> Store {
    let mut s = Store::default();
    for v in vars {
        match &v.kind {
            Kind::Real { start, slot, .. } => {
                grow(&mut s.reals, *slot);
                s.reals[*slot] = start.unwrap_or(0.0);
            }
            Kind::Integer { start, slot, .. } => {
                grow(&mut s.integers, *slot);
                s.integers[*slot] = start.unwrap_or(0);
            }
            Kind::Boolean { start, slot } => {
                grow(&mut s.booleans, *slot);
                s.booleans[*slot] = start.unwrap_or(false);
            }
            Kind::String { start, slot } => {
                grow(&mut s.strings, *slot);
                s.strings[*slot] = start.clone().unwrap_or_default();
            }
        }
    }
    s
}

fn grow<T: Default + Clone>(v: &mut Vec<T>, slot: usize) {
    if v.len() <= slot {
        v.resize(slot + 1, T::default());
    }
}

/// Finds a variable by value reference, or fails naming the reference.
pub fn lookup(vars: &[Variable], vr: u32) -> Result<&Variable, Error> {
    vars.get(vr as usize).ok_or(Error::UnknownReference { vr })
}

/// Finds a variable by name.
pub fn by_name<'a>(vars: &'a [Variable], name: &str) -> Option<&'a Variable> {
    vars.iter().find(|v| v.name == name)
}
