//! The registry: every device the DAE can hold, one line each. A line with `: SPEC` is a
//! model a study may name (its declaration, `models/spec.rs`); the others are the devices the
//! compile stage adds itself (buses, loads, meters, constants). The macro writes the
//! [`Device`] enum, its dispatch and [`MODELS`] from this one list.

use super::spec::ModelSpec;
use super::*;

macro_rules! registry {
    ($d:tt $( $(#[doc = $doc:literal])* $(#[cfg($cfg:meta)])? $variant:ident($ty:ty) $(: $spec:expr)? , )*) => {
        /// Every model the DAE can hold. An enum rather than a trait object: the residual is
        /// generic over the scalar, which a trait object cannot be.
        #[derive(Debug, Clone)]
        pub enum Device {
            $( $(#[doc = $doc])* $(#[cfg($cfg)])? $variant($ty), )*
        }

        /// `dispatch!(device, d => expr)`: `expr` with `d` bound to the model inside.
        macro_rules! dispatch {
            ($d self_:expr, $d dev:ident => $d e:expr) => {
                match $d self_ {
                    $( $(#[cfg($cfg)])? Device::$variant($d dev) => $d e, )*
                }
            };
        }
        pub(crate) use dispatch;

        /// The models a study may name, in registry order.
        pub const MODELS: &[&ModelSpec] = &[ $( $( &$spec, )? )* ];
    };
}

registry! { $
    /// Rotor of a unit feeding its own load.
    IsolatedRotor(isolated_rotor::IsolatedRotor),
    /// Constant mechanical power or field voltage (a unit without governor or exciter).
    FixedPower(fixed_power::FixedPower),
    /// A bus of the network.
    Bus(bus::BusNode),
    /// A ZIP load.
    Load(zip_load::ZipLoad),
    /// Bus frequency measurement.
    BusFrequency(bus_frequency::BusFrequency),
    /// Centre-of-inertia frequency.
    Coi(coi::Coi),
    /// A device that fails on purpose (solver tests).
    #[cfg(test)]
    Probe(probe::Probe),
    /// PSS/E HYGOV.
    Hygov(hygov::Hygov): hygov::SPEC,
    /// Kundur's linear hydro governor and turbine.
    HydroLinear(hydro_linear::HydroLinear): hydro_linear::SPEC,
    /// PSS/E TGOV1 steam turbine–governor.
    Tgov1(tgov1::Tgov1): tgov1::SPEC,
    /// PSS/E IEEEG1 IEEE type 1 steam turbine–governor.
    Ieeeg1(ieeeg1::Ieeeg1): ieeeg1::SPEC,
    /// PSS/E GAST gas turbine–governor.
    Gast(gast::Gast): gast::SPEC,
    /// PSS/E IEESGO IEEE standard steam turbine–governor.
    Ieesgo(ieesgo::Ieesgo): ieesgo::SPEC,
    /// PSS/E DEGOV Woodward diesel governor.
    Degov(degov::Degov): degov::SPEC,
    /// GENCLS classical machine.
    Gencls(gencls::Gencls): gencls::SPEC,
    /// GENROU round-rotor machine.
    Genrou(genrou::Genrou): genrou::SPEC,
    /// GENSAL salient-pole machine.
    Gensal(gensal::Gensal): gensal::SPEC,
    /// PSS/E SEXS simplified excitation system.
    Sexs(sexs::Sexs): sexs::SPEC,
    /// PSS/E ESAC1A IEEE type AC1A alternator–rectifier exciter.
    Esac1a(esac1a::Esac1a): esac1a::SPEC,
    /// PSS/E IEEET1 IEEE type 1 DC exciter.
    Ieeet1(ieeet1::Ieeet1): ieeet1::SPEC,
    /// PSS/E EXDC2 IEEE type DC2 exciter (bus-fed regulator).
    Exdc2(exdc2::Exdc2): exdc2::SPEC,
    /// PSS/E IEEEX1 IEEE type 1 / DC1 exciter.
    Ieeex1(ieeex1::Ieeex1): ieeex1::SPEC,
}

/// The model a study names, by kind and name.
pub fn find(kind: spec::Kind, name: &str) -> Option<&'static ModelSpec> {
    MODELS.iter().copied().find(|m| m.kind == kind && m.name == name)
}

/// The model a study names, by name alone.
pub fn by_name(name: &str) -> Option<&'static ModelSpec> {
    MODELS.iter().copied().find(|m| m.name == name)
}

/// The model a DYR record names (case-insensitive, as PSS/E reads them).
pub fn by_dyr(record: &str) -> Option<&'static ModelSpec> {
    MODELS.iter().copied().find(|m| m.dyr.iter().any(|d| d.eq_ignore_ascii_case(record)))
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
