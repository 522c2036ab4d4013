//! The registry macro and lookups. The list itself is in `models/mod.rs`: every device the
//! DAE can hold, one line each (`Variant(module::Type)`); a line ending in `: SPEC` is a model a
//! study may name (its declaration, `models/spec.rs`), the others are devices the compile stage
//! adds itself (buses, loads, meters, constants). From that one list the macro declares each
//! module and writes the [`Device`] enum, its dispatch and [`MODELS`].

use super::spec::{self, ModelSpec};
pub use super::{DEVICES, Device, MODELS};

/// See the module docs; `$d` is a `$` for the dispatch macro it defines.
macro_rules! registry {
    ($d:tt $( $(#[doc = $doc:literal])* $(#[cfg($cfg:meta)])? $variant:ident($module:ident :: $ty:ident) $(: $spec:ident)? , )*) => {
        $( $(#[cfg($cfg)])? pub mod $module; )*

        /// Every model the DAE can hold. An enum rather than a trait object: the residual is
        /// generic over the scalar, which a trait object cannot be.
        #[derive(Debug, Clone)]
        pub enum Device {
            $( $(#[doc = $doc])* $(#[cfg($cfg)])? $variant($module::$ty), )*
        }

        /// `dispatch!(device, d => expr)`: `expr` with `d` bound to the model inside.
        macro_rules! dispatch {
            ($d self_:expr, $d dev:ident => $d e:expr) => {
                match $d self_ {
                    $( $(#[cfg($cfg)])? Device::$variant($d dev) => $d e, )*
                }
            };
        }
        #[allow(unused_imports)]
        pub(crate) use dispatch;

        /// Every device's module and type, in registry order (`("bus", "BusNode")`).
        pub const DEVICES: &[(&str, &str)] = &[ $( $(#[cfg($cfg)])? (stringify!($module), stringify!($ty)), )* ];

        /// The models a study may name, in registry order.
        pub const MODELS: &[&$crate::models::spec::ModelSpec] = &[ $( $( &$module::$spec, )? )* ];
    };
}

/// The model a study names, by kind and name.
pub fn find(kind: spec::Kind, name: &str) -> Option<&'static ModelSpec> {
    MODELS.iter().copied().find(|m| m.kind == kind && m.name == name)
}

/// The model a study names, by name alone.
pub fn by_name(name: &str) -> Option<&'static ModelSpec> {
    MODELS.iter().copied().find(|m| m.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_dyr_names_are_unique() {
        for (i, a) in MODELS.iter().enumerate() {
            for b in &MODELS[i + 1..] {
                assert_ne!(a.name, b.name);
                assert!(a.dyr.iter().all(|d| !b.dyr.contains(d)), "{} and {} share a DYR name", a.name, b.name);
            }
        }
    }
}
