//! The DAE: devices and their variables assembled into one semi-explicit index-1 system
//!
//! ```text
//! dx/dt = f(x, y),   0 = g(x, y),   z = [x; y]
//! ```
//!
//! with a global index map (states first, then algebraics), variable and equation names for
//! reports, and a sparse Jacobian pattern computed once. Row `i` of the residual is the
//! equation carried by variable `i` (its derivative for a state, its algebraic equation
//! otherwise), so the Jacobian's diagonal is structurally present.

use crate::models::Device;
use crate::source::Span;
use num_dual::Dual64;

/// Identifies a device in a [`Dae`] (or a [`DaeBuilder`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceId(pub usize);

/// One of a device's own variables, by local index (states first, then algebraics).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VarRef {
    /// Owner.
    pub device: DeviceId,
    /// Local index among the owner's own variables.
    pub local: usize,
}

/// A device in the system.
#[derive(Debug, Clone)]
pub struct Slot {
    /// Instance name (`CHRF_G1`).
    pub name: String,
    /// Where it was declared.
    pub span: Span,
    /// The model.
    pub device: Device,
    /// Global index of each local variable (own states, own algebraics, inputs).
    pub vars: Vec<usize>,
    /// Global row of each output: the own variables' rows, then the rows injected into.
    pub rows: Vec<usize>,
    /// First guard index of this device in the system's guard vector.
    pub guard_offset: usize,
}

/// Adds devices, then wires inputs, then builds the [`Dae`].
#[derive(Debug, Default)]
pub struct DaeBuilder {
    slots: Vec<Pending>,
}

#[derive(Debug)]
struct Pending {
    name: String,
    span: Span,
    device: Device,
    inputs: Vec<Option<VarRef>>,
    injections: Vec<Option<VarRef>>,
}

/// A wiring mistake (a bug in the compiling stage, not a user error).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    /// An input was never connected.
    #[error("input `{input}` of device `{device}` is not connected")]
    Unconnected {
        /// Device name.
        device: String,
        /// Input name.
        input: String,
    },
    /// A reference names a device or variable that does not exist.
    #[error("a connection refers to a variable that does not exist")]
    BadReference,
}

impl DaeBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a device; its inputs are connected later.
    pub fn add(&mut self, name: impl Into<String>, span: Span, device: Device) -> DeviceId {
        let (n_in, n_inj) = (device.n_inputs(), device.n_injections());
        self.slots.push(Pending {
            name: name.into(),
            span,
            device,
            inputs: vec![None; n_in],
            injections: vec![None; n_inj],
        });
        DeviceId(self.slots.len() - 1)
    }

    /// Connects input `input` (local input index) of `to` to the variable `from`.
    pub fn connect(&mut self, to: DeviceId, input: usize, from: VarRef) -> Result<(), BuildError> {
        let slot = self.slots.get_mut(to.0).ok_or(BuildError::BadReference)?;
        let cell = slot.inputs.get_mut(input).ok_or(BuildError::BadReference)?;
        *cell = Some(from);
        Ok(())
    }

    /// Adds injection `k` of `from` to the equation row of the variable `into`.
    pub fn inject(&mut self, from: DeviceId, k: usize, into: VarRef) -> Result<(), BuildError> {
        let slot = self.slots.get_mut(from.0).ok_or(BuildError::BadReference)?;
        let cell = slot.injections.get_mut(k).ok_or(BuildError::BadReference)?;
        *cell = Some(into);
        Ok(())
    }

    /// The device added as `id`, to read its variable names.
    pub fn device(&self, id: DeviceId) -> Option<&Device> {
        self.slots.get(id.0).map(|p| &p.device)
    }

    /// A device's own state by name, for wiring.
    pub fn var(&self, device: DeviceId, name: &str) -> Result<VarRef, BuildError> {
        let d = &self.slots.get(device.0).ok_or(BuildError::BadReference)?.device;
        let local = d.states().iter().chain(d.algebraics()).position(|n| *n == name).ok_or(BuildError::BadReference)?;
        Ok(VarRef { device, local })
    }

    /// Numbers the variables (states first, then algebraics, each in device order), resolves
    /// the inputs and computes the Jacobian pattern.
    pub fn build(self) -> Result<Dae, BuildError> {
        let n_states: usize = self.slots.iter().map(|s| s.device.states().len()).sum();
        let mut next_state = 0;
        let mut next_alg = n_states;
        let mut own: Vec<Vec<usize>> = Vec::with_capacity(self.slots.len());
        let mut names = Vec::new();
        let mut alg_names = Vec::new();
        for Pending { name, device: d, .. } in &self.slots {
            let mut idx = Vec::new();
            for s in d.states() {
                idx.push(next_state);
                next_state += 1;
                names.push(format!("{name}.{}.{s}", d.kind()));
            }
            for a in d.algebraics() {
                idx.push(next_alg);
                next_alg += 1;
                alg_names.push(format!("{name}.{}.{a}", d.kind()));
            }
            own.push(idx);
        }
        names.extend(alg_names);
        let mut slots = Vec::with_capacity(self.slots.len());
        let mut guard_offset = 0;
        let global =
            |r: VarRef| own.get(r.device.0).and_then(|o| o.get(r.local)).copied().ok_or(BuildError::BadReference);
        for (i, Pending { name, span, device, inputs, injections }) in self.slots.into_iter().enumerate() {
            let unconnected = |k: usize, what: &str| BuildError::Unconnected {
                device: name.clone(),
                input: device.inputs().get(k).map_or_else(|| format!("{what} {k}"), std::string::ToString::to_string),
            };
            let mut vars = own[i].clone();
            for (k, input) in inputs.iter().enumerate() {
                vars.push(global(input.ok_or_else(|| unconnected(k, "input"))?)?);
            }
            let mut rows = own[i].clone();
            for (k, inj) in injections.iter().enumerate() {
                rows.push(global(inj.ok_or_else(|| unconnected(k, "injection"))?)?);
            }
            let n_guards = device.n_guards();
            slots.push(Slot { name, span, device, vars, rows, guard_offset });
            guard_offset += n_guards;
        }
        Ok(Dae::new(slots, n_states, names, guard_offset))
    }
}

/// The assembled system.
#[derive(Debug, Clone)]
pub struct Dae {
    /// Devices.
    pub slots: Vec<Slot>,
    /// Number of states (the first `n_states` variables).
    pub n_states: usize,
    /// Variable names, `DEVICE.model.var`.
    pub names: Vec<String>,
    /// Total number of guards.
    pub n_guards: usize,
    /// Jacobian pattern `(row, col)`, device by device, column-major within a device.
    pub pattern: Vec<(usize, usize)>,
    /// For each variable: the device that owns it and its local index.
    pub owner: Vec<(usize, usize)>,
    /// The slots with guards: the guards are evaluated at every step, and most devices have
    /// none.
    guarded: Vec<usize>,
    /// Every slot's variables and rows, flat and checked: the residual's gather and scatter.
    wiring: Wiring,
    scratch: Scratch,
}

/// The global indices of every slot's local variables (`var`) and output rows (`row`), slot
/// after slot, each slot's share from `start[s]` to `start[s + 1]`. Private and checked when
/// built (every index below the variable count, no slot wider than the scratch), so the
/// residual can gather and scatter without a bounds check per entry: with them the gather cost
/// three times the loads (docs/performance.md, "Per-step work").
#[derive(Debug, Clone, Default)]
struct Wiring {
    var: Vec<u32>,
    var_start: Vec<usize>,
    row: Vec<u32>,
    row_start: Vec<usize>,
}

impl Wiring {
    /// `None` when an index or a slot's width is out of range (never, from `DaeBuilder`).
    fn new(slots: &[Slot], n: usize, width: usize) -> Option<Self> {
        let mut w = Wiring { var_start: vec![0], row_start: vec![0], ..Wiring::default() };
        let index = |g: usize| (g < n).then(|| u32::try_from(g).ok()).flatten();
        for slot in slots {
            if slot.vars.len() > width || slot.rows.len() > width {
                return None;
            }
            for &g in &slot.vars {
                w.var.push(index(g)?);
            }
            for &g in &slot.rows {
                w.row.push(index(g)?);
            }
            w.var_start.push(w.var.len());
            w.row_start.push(w.row.len());
        }
        Some(w)
    }
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    v: Vec<f64>,
    /// Every slot's local variables and outputs, in [`Wiring`]'s order.
    all_v: Vec<f64>,
    all_out: Vec<f64>,
    vd: Vec<Dual64>,
    outd: Vec<Dual64>,
}

impl Dae {
    fn new(slots: Vec<Slot>, n_states: usize, names: Vec<String>, n_guards: usize) -> Self {
        let mut pattern = Vec::new();
        let mut owner = vec![(0, 0); names.len()];
        let mut max_local = 0;
        for (s, slot) in slots.iter().enumerate() {
            max_local = max_local.max(slot.vars.len()).max(slot.rows.len());
            for k in 0..slot.vars.len() {
                for &row in &slot.rows {
                    pattern.push((row, slot.vars[k]));
                }
            }
            for i in 0..slot.device.n_own() {
                owner[slot.vars[i]] = (s, i);
            }
        }
        let wiring = Wiring::new(&slots, names.len(), max_local).expect("the builder's indices are in range");
        let scratch = Scratch {
            v: vec![0.0; max_local],
            all_v: vec![0.0; wiring.var.len()],
            all_out: vec![0.0; wiring.row.len()],
            vd: vec![Dual64::from(0.0); max_local],
            outd: vec![Dual64::from(0.0); max_local],
        };
        let guarded = (0..slots.len()).filter(|&s| slots[s].device.n_guards() > 0).collect();
        Dae { slots, n_states, names, n_guards, pattern, owner, guarded, wiring, scratch }
    }

    /// Number of variables.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// True for an empty system.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Global index of a device's own variable.
    pub fn index(&self, r: VarRef) -> Option<usize> {
        let slot = self.slots.get(r.device.0)?;
        (r.local < slot.device.n_own()).then(|| slot.vars[r.local])
    }

    /// Global index of a device's own variable by name.
    pub fn index_of(&self, device: DeviceId, name: &str) -> Option<usize> {
        let d = &self.slots.get(device.0)?.device;
        let local = d.states().iter().chain(d.algebraics()).position(|n| *n == name)?;
        self.index(VarRef { device, local })
    }

    /// `out = [f(z); g(z)]`: every device's own equations, plus what it injects into other
    /// rows.
    pub fn residual(&mut self, z: &[f64], out: &mut [f64]) {
        let w = &self.wiring;
        let Scratch { all_v, all_out, .. } = &mut self.scratch;
        assert!(z.len() == self.names.len() && out.len() == z.len(), "residual of a different size");
        // Every slot's variables in one pass, then every device, then every output in one
        // pass: the passes are long loops, where per-slot loops of a few entries each spent
        // more on their setup than on the entries.
        for (v, &g) in all_v.iter_mut().zip(&w.var) {
            // SAFETY: `Wiring::new` checked every index against the variable count, the
            // length of `z` and `out` (asserted above).
            *v = unsafe { *z.get_unchecked(g as usize) };
        }
        let spans = w.var_start.windows(2).zip(w.row_start.windows(2));
        for (slot, (vars, rows)) in self.slots.iter().zip(spans) {
            slot.device.residual(&all_v[vars[0]..vars[1]], &mut all_out[rows[0]..rows[1]]);
        }
        out.fill(0.0);
        for (&l, &row) in all_out.iter().zip(&w.row) {
            // SAFETY: as above.
            unsafe { *out.get_unchecked_mut(row as usize) += l };
        }
    }

    /// Jacobian `∂[f; g]/∂z` at `z`, values in [`Dae::pattern`] order, by forward-mode
    /// automatic differentiation of each device's residual (one dual direction per local
    /// variable).
    pub fn jacobian(&mut self, z: &[f64], values: &mut [f64]) {
        let Scratch { vd, outd, .. } = &mut self.scratch;
        let mut p = 0;
        for slot in &self.slots {
            let n = slot.vars.len();
            let m = slot.rows.len();
            for (k, &g) in slot.vars.iter().enumerate() {
                vd[k] = Dual64::from(z[g]);
            }
            for k in 0..n {
                vd[k].eps = 1.0;
                slot.device.residual(&vd[..n], &mut outd[..m]);
                vd[k].eps = 0.0;
                for o in &outd[..m] {
                    values[p] = o.eps;
                    p += 1;
                }
            }
        }
    }

    /// All guards at `z`, device by device.
    pub fn guards(&mut self, z: &[f64], out: &mut [f64]) {
        let v = &mut self.scratch.v;
        for slot in self.guarded.iter().map(|&s| &self.slots[s]) {
            let ng = slot.device.n_guards();
            for (k, &g) in slot.vars.iter().enumerate() {
                v[k] = z[g];
            }
            slot.device.guards(&v[..slot.vars.len()], &mut out[slot.guard_offset..slot.guard_offset + ng]);
        }
    }

    /// Global variable pairs `(re, im)` that are phasors in the synchronous frame
    /// ([`Model::phasors`](crate::models::Model::phasors)).
    pub fn phasors(&self) -> Vec<(usize, usize)> {
        self.slots
            .iter()
            .flat_map(|s| s.device.phasors().iter().filter_map(|&(re, im)| Some((*s.vars.get(re)?, *s.vars.get(im)?))))
            .collect()
    }

    /// The device and local guard index of global guard `k`.
    pub fn guard_owner(&self, k: usize) -> Option<(usize, usize)> {
        self.slots
            .iter()
            .enumerate()
            .find(|(_, s)| k >= s.guard_offset && k < s.guard_offset + s.device.n_guards())
            .map(|(i, s)| (i, k - s.guard_offset))
    }

    /// Applies guard `k`'s transition; own states the device resets are written back to `z`.
    pub fn cross(&mut self, k: usize, z: &mut [f64]) -> Option<Crossed> {
        let (s, local) = self.guard_owner(k)?;
        let v = &mut self.scratch.v;
        let slot = &mut self.slots[s];
        for (i, &g) in slot.vars.iter().enumerate() {
            v[i] = z[g];
        }
        let before = slot.device.operated(local);
        let text = slot.device.cross(local, &mut v[..slot.vars.len()]);
        for i in 0..slot.device.states().len() {
            z[slot.vars[i]] = v[i];
        }
        let operated = (!before && slot.device.operated(local)).then_some(local);
        Some(Crossed { device: slot.name.clone(), text, operated })
    }

    /// The local name of variable `i` (`dw`), without its device and model.
    pub fn local_name(&self, i: usize) -> &'static str {
        let (s, local) = self.owner[i];
        let d = &self.slots[s].device;
        d.states().iter().chain(d.algebraics()).nth(local).copied().unwrap_or("?")
    }

    /// The devices whose outputs are added into row `i`: its owner first, then the devices
    /// that inject into it, in device order.
    pub fn row_sources(&self, i: usize) -> Vec<usize> {
        let owner = self.owner[i].0;
        let injectors = self.slots.iter().enumerate().filter(|&(s, slot)| {
            s != owner && slot.rows.get(slot.device.n_own()..).is_some_and(|inj| inj.contains(&i))
        });
        std::iter::once(owner).chain(injectors.map(|(s, _)| s)).collect()
    }

    /// The Jacobian's structure by row: the distinct columns of each row, ascending (the
    /// union of [`Dae::pattern`]'s entries, which repeat where devices share a row).
    pub fn row_columns(&self) -> Vec<Vec<usize>> {
        let mut rows = vec![Vec::new(); self.len()];
        for &(r, c) in &self.pattern {
            rows[r].push(c);
        }
        for cols in &mut rows {
            cols.sort_unstable();
            cols.dedup();
        }
        rows
    }

    /// Which device and equation row `i` belongs to.
    pub fn describe_row(&self, i: usize) -> (&Slot, &'static str) {
        let (s, local) = self.owner[i];
        let slot = &self.slots[s];
        (slot, slot.device.equations().get(local).copied().unwrap_or("?"))
    }
}

/// A guard's transition, for the event log.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossed {
    /// The device's name.
    pub device: String,
    /// What happened.
    pub text: String,
    /// The protection stage that operated by it ([`crate::models::Model::operated`]).
    pub operated: Option<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fixed_power::FixedPower;
    use crate::models::isolated_rotor::IsolatedRotor;
    use crate::source::{FileId, Span};

    /// A rotor (TM 2 s, KD 1, load 0.8) on a constant mechanical power of 0.7.
    fn rotor_on_fixed_power() -> Dae {
        let span = Span::new(FileId(0), 0, 0);
        let mut b = DaeBuilder::new();
        let pm = b.add("G", span, Device::FixedPower(FixedPower { p0: 0.7, field: false, gate_flow: None }));
        let rotor = b.add("G", span, Device::IsolatedRotor(IsolatedRotor { tm: 2.0, kd: 1.0, pl: 0.8, pe: false }));
        let pm_var = b.var(pm, "Pm").expect("Pm exists");
        b.connect(rotor, 0, pm_var).expect("input 0 exists");
        b.build().expect("connected")
    }

    #[test]
    fn wires_and_orders_states_before_algebraics() {
        let mut dae = rotor_on_fixed_power();
        assert_eq!(dae.names, ["G.rotor.dw", "G.constant power.Pm"]);
        let z = [0.0, 0.7];
        let mut out = [0.0; 2];
        dae.residual(&z, &mut out);
        assert!((out[0] - (0.7 - 0.8) / 2.0).abs() < 1e-15);
        let mut jac = vec![0.0; dae.pattern.len()];
        dae.jacobian(&z, &mut jac);
        // d(Pm − P0)/dPm = 1, d(dω/dt)/dPm = 1/TM at Δω = 0.
        let at =
            |r, c| dae.pattern.iter().zip(&jac).filter(|((i, j), _)| (*i, *j) == (r, c)).map(|(_, v)| v).sum::<f64>();
        assert_eq!(at(1, 1), 1.0);
        assert!((at(0, 1) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn names_rows_and_structure() {
        let dae = rotor_on_fixed_power();
        assert_eq!((dae.local_name(0), dae.local_name(1)), ("dw", "Pm"));
        assert_eq!(dae.row_sources(0), [1]);
        assert_eq!(dae.row_sources(1), [0]);
        // dΔω/dt depends on Δω and Pm; Pm − P0 on Pm only (its pattern entry is still kept).
        assert_eq!(dae.row_columns(), [vec![0, 1], vec![1]]);
    }

    #[test]
    fn unconnected_input_is_reported() {
        let span = Span::new(FileId(0), 0, 0);
        let mut b = DaeBuilder::new();
        b.add("G", span, Device::IsolatedRotor(IsolatedRotor { tm: 2.0, kd: 1.0, pl: 0.8, pe: false }));
        assert!(matches!(b.build(), Err(BuildError::Unconnected { .. })));
    }
}
