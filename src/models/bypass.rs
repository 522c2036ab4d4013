//! Local layouts of models whose blocks a zero time constant bypasses (PSS/E; reference
//! models.md §0.3). A bypassed block has no state: its variable becomes algebraic,
//! `0 = x − input`, so the linearisation has no spurious zero eigenvalue. Own variables are
//! laid out as `[states (canonical order, minus the bypassed), the fixed algebraics, the
//! bypassed variables (same order)]`; every layout is computed at compile time, indexed by the
//! bypass mask.

/// One layout: `N` canonical variables, `L = N + fixed algebraics` own variables.
#[derive(Debug, Clone, Copy)]
pub struct Layout<const N: usize, const L: usize> {
    /// Own variable names in local order.
    pub names: [&'static str; L],
    /// The equation of each, same order.
    pub equations: [&'static str; L],
    /// Number of states; the first fixed algebraic sits at this index.
    pub n_states: usize,
    /// Local index of each canonical variable.
    pub at: [usize; N],
}

impl<const N: usize, const L: usize> Layout<N, L> {
    /// The states' names (the first `n_states` own variables).
    pub fn states(&'static self) -> &'static [&'static str] {
        &self.names[..self.n_states]
    }

    /// The algebraic variables' names: the fixed ones, then the bypassed ones.
    pub fn algebraics(&'static self) -> &'static [&'static str] {
        &self.names[self.n_states..]
    }
}

/// What a layout is made of: the canonical variables with their state and bypass equations,
/// and the fixed algebraic variables with theirs.
pub struct Spec<const N: usize> {
    /// Canonical variable names.
    pub names: [&'static str; N],
    /// Equation of each as a state.
    pub state_eq: [&'static str; N],
    /// Equation of each when bypassed.
    pub bypass_eq: [&'static str; N],
    /// Fixed algebraic variables `(name, equation)`, after the states.
    pub fixed: &'static [(&'static str, &'static str)],
}

/// The layout for one bypass mask (bit `k` set: variable `k` bypassed).
pub const fn layout<const N: usize, const L: usize>(spec: &Spec<N>, bypass: usize) -> Layout<N, L> {
    let mut l = Layout { names: [""; L], equations: [""; L], n_states: 0, at: [0; N] };
    let mut i = 0;
    let mut k = 0;
    while k < N {
        if bypass & (1 << k) == 0 {
            (l.names[i], l.equations[i], l.at[k]) = (spec.names[k], spec.state_eq[k], i);
            i += 1;
        }
        k += 1;
    }
    l.n_states = i;
    let mut f = 0;
    while f < spec.fixed.len() {
        (l.names[i], l.equations[i]) = spec.fixed[f];
        i += 1;
        f += 1;
    }
    k = 0;
    while k < N {
        if bypass & (1 << k) != 0 {
            (l.names[i], l.equations[i], l.at[k]) = (spec.names[k], spec.bypass_eq[k], i);
            i += 1;
        }
        k += 1;
    }
    l
}

/// Every layout, indexed by the bypass mask; `M` must be `1 << N`.
pub const fn all<const N: usize, const L: usize, const M: usize>(spec: &Spec<N>) -> [Layout<N, L>; M] {
    let mut t = [layout(spec, 0); M];
    let mut m = 1;
    while m < M {
        t[m] = layout(spec, m);
        m += 1;
    }
    t
}

/// The layouts of a model with too many bypassable blocks to tabulate all `2^N` masks at
/// compile time (a dual-input stabiliser has 16 and more): each layout is built the first time
/// its mask is asked for and kept for the program's life, so an instance holds a `&'static`
/// layout as the tabulated models do. At most one per distinct mask is ever made.
pub struct Interned<const N: usize, const L: usize> {
    spec: &'static Spec<N>,
    made: std::sync::Mutex<Vec<(usize, &'static Layout<N, L>)>>,
}

impl<const N: usize, const L: usize> Interned<N, L> {
    /// No layout made yet.
    pub const fn new(spec: &'static Spec<N>) -> Self {
        Interned { spec, made: std::sync::Mutex::new(Vec::new()) }
    }

    /// The layout for `mask` (bit `k` set: variable `k` bypassed).
    pub fn get(&self, mask: usize) -> &'static Layout<N, L> {
        // A panic elsewhere while holding the lock leaves the list whole (only pushes happen).
        let mut made = self.made.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, l)) = made.iter().find(|(m, _)| *m == mask) {
            return l;
        }
        let l: &'static Layout<N, L> = Box::leak(Box::new(layout(self.spec, mask)));
        made.push((mask, l));
        l
    }
}

/// The [`Model`](super::Model) methods of a governor whose own variables follow a bypass
/// layout (its `layout()` method): `kind`, `states`, `algebraics`, `inputs`, `equations`. Its
/// one input is `Δω`, or those its method named after `inputs:` gives.
macro_rules! layout_governor {
    ($kind:literal) => {
        $crate::models::bypass::layout_governor!(@layout $kind);

        fn inputs(&self) -> &'static [&'static str] {
            &["dw"]
        }
    };
    ($kind:literal, inputs: $inputs:ident) => {
        $crate::models::bypass::layout_governor!(@layout $kind);

        fn inputs(&self) -> &'static [&'static str] {
            self.$inputs()
        }
    };
    (@layout $kind:literal) => {
        fn kind(&self) -> &'static str {
            $kind
        }

        fn states(&self) -> &'static [&'static str] {
            self.layout().states()
        }

        fn algebraics(&self) -> &'static [&'static str] {
            self.layout().algebraics()
        }

        fn equations(&self) -> &'static [&'static str] {
            &self.layout().equations
        }
    };
}
pub(crate) use layout_governor;

/// Equation of a lag `T dx/dt = u − x` (as `dx/dt`), or of its bypass `0 = x − u`.
#[inline]
pub fn lag<T: super::Scalar>(bypassed: bool, t: f64, u: T, x: T) -> T {
    if bypassed { x - u } else { (u - x) / t }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: Spec<3> = Spec {
        names: ["a", "b", "c"],
        state_eq: ["da", "db", "dc"],
        bypass_eq: ["0 = a − u", "0 = b − a", "0 = c − b"],
        fixed: &[("y", "0 = y − c")],
    };

    #[test]
    fn bypassed_variables_move_after_the_fixed_algebraics_in_canonical_order() {
        let all = all::<3, 4, 8>(&SPEC);
        let none = &all[0];
        assert_eq!((none.names, none.n_states, none.at), (["a", "b", "c", "y"], 3, [0, 1, 2]));
        let l = &all[0b101]; // a and c bypassed
        assert_eq!(l.names, ["b", "y", "a", "c"]);
        assert_eq!(l.equations, ["db", "0 = y − c", "0 = a − u", "0 = c − b"]);
        assert_eq!((l.n_states, l.at), (1, [2, 0, 3]));
        assert_eq!(lag(true, 2.0, 1.0f64, 3.0), 2.0);
        assert_eq!(lag(false, 2.0, 1.0f64, 3.0), -1.0);
    }

    #[test]
    fn an_interned_layout_is_the_tabulated_one_made_once() {
        static MADE: Interned<3, 4> = Interned::new(&SPEC);
        let all = all::<3, 4, 8>(&SPEC);
        for (mask, want) in all.iter().enumerate() {
            let l = MADE.get(mask);
            assert_eq!((l.names, l.equations, l.n_states, l.at), (want.names, want.equations, want.n_states, want.at));
            assert!(std::ptr::eq(l, MADE.get(mask)), "made once");
        }
    }
}
