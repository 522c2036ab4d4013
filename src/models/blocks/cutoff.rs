//! A stabiliser's output cutoff by terminal voltage (PSS/E's `VCU`, `VCL`; IEEE 421.5): the
//! output is the limited signal while `VCL < vt < VCU` and zero outside. A bound of 0 is not
//! used. Shared by the stabilisers that have one.

/// Where the terminal voltage is against the cutoff band.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Band {
    /// Inside (or no cutoff): the output is the limited signal.
    In,
    /// At or above `VCU`: the output is 0.
    Above,
    /// At or below `VCL`: the output is 0.
    Below,
}

impl Band {
    /// The band a voltage `vt` starts in.
    pub fn at(vt: f64, vcu: f64, vcl: f64) -> Band {
        if vcu != 0.0 && vt >= vcu {
            Band::Above
        } else if vcl != 0.0 && vt <= vcl {
            Band::Below
        } else {
            Band::In
        }
    }

    /// Its two guards: inside, `VCU − vt` and `vt − VCL` (`+∞` for a bound not used); above,
    /// `vt − VCU`; below, `VCL − vt`.
    pub fn guards(self, vt: f64, vcu: f64, vcl: f64) -> [f64; 2] {
        let used = |bound: f64, g: f64| if bound == 0.0 { f64::INFINITY } else { g };
        match self {
            Band::In => [used(vcu, vcu - vt), used(vcl, vt - vcl)],
            Band::Above => [vt - vcu, f64::INFINITY],
            Band::Below => [f64::INFINITY, vcl - vt],
        }
    }

    /// The band after guard `k` (0 or 1 of [`Band::guards`]) crossed, and the log's text.
    pub fn cross(self, k: usize) -> (Band, String) {
        let to = match (self, k) {
            (Band::In, 0) => Band::Above,
            (Band::In, _) => Band::Below,
            _ => Band::In,
        };
        (to, format!("cutoff {} → {}", self.name(), to.name()))
    }

    /// The mode's name.
    pub fn name(self) -> &'static str {
        match self {
            Band::In => "inside",
            Band::Above => "cut off above VCU",
            Band::Below => "cut off below VCL",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_band_follows_the_voltage_and_an_unused_bound_never_cuts_off() {
        assert_eq!(Band::at(1.2, 1.1, 0.9), Band::Above);
        assert_eq!(Band::at(0.8, 1.1, 0.9), Band::Below);
        assert_eq!(Band::at(1.0, 1.1, 0.9), Band::In);
        assert_eq!(Band::at(5.0, 0.0, 0.0), Band::In);
        assert_eq!(Band::In.guards(1.0, 0.0, 0.9), [f64::INFINITY, 1.0 - 0.9]);
        let (up, text) = Band::In.cross(0);
        assert_eq!((up, text.as_str()), (Band::Above, "cutoff inside → cut off above VCU"));
        assert_eq!(Band::In.cross(1).0, Band::Below);
        assert_eq!(Band::Below.cross(1).0, Band::In);
        assert!(Band::Above.guards(1.05, 1.1, 0.9)[0] < 0.0, "back below VCU: the guard crosses");
    }
}
