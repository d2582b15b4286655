//! Warnings (docs/spec.md 7.1): specs that are valid but probably not what their author meant.
//! `gaitlab check` prints them; `check --deny-warnings` makes them errors.

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::PathBuf;

use crate::error::Location;
use crate::expr::Expr;
use crate::spec::Spec;

use super::resolver::Resolver;
use super::{Action, Model, SymKind};

/// A valid spec that is probably a mistake, with where it is (file, line, column, key).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    pub file: PathBuf,
    pub location: Location,
    /// Dotted key path, e.g. `resets.heel_strike.map`.
    pub key: String,
    pub kind: WarningKind,
}

/// What a [`Warning`] is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum WarningKind {
    /// A reset with a `map` (a relabelling) that neither maps nor sets `coordinate`, which
    /// the mode it leads to frees: the coordinate keeps its old value under its new meaning.
    UnmappedCoordinate {
        reset: String,
        coordinate: String,
        mode: String,
    },
    /// A coordinate locked in every mode that no reset assigns: it never changes.
    NeverFreed { coordinate: String },
    /// A body whose position and orientation depend on no coordinate: it never moves.
    StaticBody { body: String },
    /// A guard that is identically zero when its mode starts (entered through `guard` of
    /// mode `from`): a crossing at the start is not reported.
    GuardZeroAtStart {
        mode: String,
        guard: String,
        from: String,
    },
    /// A parameter that no expression of the model uses (checks do not count).
    UnusedParameter { parameter: String },
}

impl WarningKind {
    /// A short stable name for the kind (the `kind` of `check --json`).
    pub fn name(&self) -> &'static str {
        match self {
            WarningKind::UnmappedCoordinate { .. } => "unmapped_coordinate",
            WarningKind::NeverFreed { .. } => "never_freed",
            WarningKind::StaticBody { .. } => "static_body",
            WarningKind::GuardZeroAtStart { .. } => "guard_zero_at_start",
            WarningKind::UnusedParameter { .. } => "unused_parameter",
        }
    }
}

impl fmt::Display for WarningKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WarningKind::UnmappedCoordinate {
                reset,
                coordinate,
                mode,
            } => write!(
                f,
                "reset `{reset}` relabels the coordinates with `map` but leaves `{coordinate}` unmapped, and mode `{mode}` after it frees `{coordinate}`: it keeps its old value under its new meaning; write `map.{coordinate} = \"{coordinate}\"` if that is meant"
            ),
            WarningKind::NeverFreed { coordinate } => write!(
                f,
                "coordinate `{coordinate}` is locked in every mode and no reset sets or maps it: it never changes"
            ),
            WarningKind::StaticBody { body } => write!(
                f,
                "body `{body}` does not move: its position depends on no coordinate (it adds no kinetic energy and a constant potential)"
            ),
            WarningKind::GuardZeroAtStart { mode, guard, from } => write!(
                f,
                "guard `{guard}` of mode `{mode}` is identically zero when the mode starts (after `{from}`): a crossing at the start is not reported, its first move away from zero sets its sign, and it fires only when it comes back through zero (docs/spec.md 4.17); write `starts_at_zero = true` in the guard if that is meant"
            ),
            WarningKind::UnusedParameter { parameter } => write!(
                f,
                "parameter `{parameter}` is used by no expression of the model (checks do not count)"
            ),
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: warning: key `{}`: {}",
            self.file.display(),
            self.location.line,
            self.location.column,
            self.key,
            self.kind
        )
    }
}

/// Random states per transition for the zero-at-start test.
const SAMPLES: usize = 6;
/// `|h| <= ZERO_TOL` at every sample: identically zero.
const ZERO_TOL: f64 = 1e-10;
/// Most expression nodes the zero-at-start test evaluates for one spec (then it stops, so
/// that a spec with very many guards is still checked in bounded time; docs/limits.md).
pub const MAX_WARNING_WORK: usize = 20_000_000;

impl Resolver<'_> {
    /// Every warning of the resolved model `m` of `spec`, in spec order of the kinds above.
    pub(super) fn warnings(&self, spec: &Spec, m: &Model) -> Vec<Warning> {
        let mut w = self.unmapped_coordinates(spec, m);
        w.extend(self.never_freed(spec, m));
        w.extend(self.static_bodies(spec, m));
        w.extend(self.guards_zero_at_start(spec, m));
        w.extend(self.unused_parameters(spec, m));
        w
    }

    fn warning(&self, at: usize, key: String, kind: WarningKind) -> Warning {
        Warning {
            file: self.file.clone(),
            location: self.loc(at),
            key,
            kind,
        }
    }

    /// Resets with a `map` that leave a coordinate the next mode frees unmapped and unset.
    fn unmapped_coordinates(&self, spec: &Spec, m: &Model) -> Vec<Warning> {
        let mut out = Vec::new();
        let mut seen = HashSet::new();
        for md in &m.modes {
            for g in &md.guards {
                let Action::Transition {
                    next,
                    reset: Some(r),
                } = g.action
                else {
                    continue;
                };
                let (rname, decl) = spec.resets.get_index(r).expect("a resolved reset");
                let d = decl.get_ref();
                if d.map.is_empty() {
                    continue;
                }
                let assigned: HashSet<&str> = d
                    .map
                    .keys()
                    .chain(d.set.keys())
                    .map(|k| k.get_ref().as_str())
                    .collect();
                for c in m.modes[next].free(m.nq()) {
                    let cname = &m.coords[c].name;
                    if assigned.contains(cname.as_str()) || !seen.insert((r, c)) {
                        continue;
                    }
                    let at = d
                        .map
                        .keys()
                        .next()
                        .map_or(decl.span().start, |k| k.span().start);
                    out.push(self.warning(
                        at,
                        format!("resets.{}.map", rname.get_ref()),
                        WarningKind::UnmappedCoordinate {
                            reset: rname.get_ref().clone(),
                            coordinate: cname.clone(),
                            mode: m.modes[next].name.clone(),
                        },
                    ));
                }
            }
        }
        out
    }

    /// Coordinates locked in every mode that no reset sets or maps.
    fn never_freed(&self, spec: &Spec, m: &Model) -> Vec<Warning> {
        let assigned: HashSet<&str> = spec
            .resets
            .values()
            .flat_map(|r| r.get_ref().map.keys().chain(r.get_ref().set.keys()))
            .map(|k| k.get_ref().as_str())
            .collect();
        let mut out = Vec::new();
        for (c, (name, _)) in spec.coordinates.iter().enumerate() {
            let locked_everywhere = m.modes.iter().all(|md| md.locked.contains(&c));
            if locked_everywhere && !assigned.contains(name.get_ref().as_str()) {
                out.push(self.warning(
                    name.span().start,
                    format!("coordinates.{}", name.get_ref()),
                    WarningKind::NeverFreed {
                        coordinate: name.get_ref().clone(),
                    },
                ));
            }
        }
        out
    }

    /// Bodies whose position and angle mention no coordinate.
    fn static_bodies(&self, spec: &Spec, m: &Model) -> Vec<Warning> {
        let mut out = Vec::new();
        for (b, (name, _)) in m.bodies.iter().zip(&spec.bodies) {
            let mut moves = false;
            for e in [Some(&b.x), Some(&b.y), b.angle.as_ref()]
                .into_iter()
                .flatten()
            {
                e.visit_symbols(&mut |s, _| {
                    moves |= matches!(self.symbols.get(s), Some(SymKind::Coord(_)));
                });
            }
            if !moves {
                out.push(self.warning(
                    name.span().start,
                    format!("bodies.{}", name.get_ref()),
                    WarningKind::StaticBody {
                        body: b.name.clone(),
                    },
                ));
            }
        }
        out
    }

    /// Parameters that no expression of the model mentions (a per-leg parameter counts as
    /// used when its role-bound parameter is).
    fn unused_parameters(&self, spec: &Spec, m: &Model) -> Vec<Warning> {
        let mut used: HashSet<String> = HashSet::new();
        let mut add = |e: &Expr| {
            e.visit_symbols(&mut |s, _| {
                used.insert(s.to_string());
            })
        };
        for e in m.evaluated_exprs() {
            add(e);
        }
        if let Some(i) = m.gait.as_ref().and_then(|g| g.energy_param) {
            used.insert(m.params[i].name.clone());
        }
        for r in &m.role_params {
            if used.contains(&r.name) {
                for p in &m.params {
                    if p.leg.as_ref().is_some_and(|(base, _)| base == &r.base) {
                        used.insert(p.name.clone());
                    }
                }
            }
        }
        let mut out = Vec::new();
        for (p, (name, _)) in m.params.iter().zip(&spec.parameters) {
            if !used.contains(&p.name) {
                out.push(self.warning(
                    name.span().start,
                    format!("parameters.{}", name.get_ref()),
                    WarningKind::UnusedParameter {
                        parameter: p.name.clone(),
                    },
                ));
            }
        }
        out
    }

    /// Guards identically zero at the start of their mode: for every transition into the
    /// mode, the guard after the transition's reset (`h ∘ R`) vanishes at random states, or
    /// (the same surface) is a constant multiple of the guard that fired.
    fn guards_zero_at_start(&self, spec: &Spec, m: &Model) -> Vec<Warning> {
        let mut out = Vec::new();
        let mut seen = HashSet::new();
        let Some(values) = self.defaults.first() else {
            return out;
        };
        let after_swap = self.defaults.get(1).unwrap_or(values);
        let size = |e: &Expr| e.size_and_depth().0;
        let reset_size: Vec<usize> = m
            .resets
            .iter()
            .map(|r| {
                [&r.set, &r.map]
                    .into_iter()
                    .flatten()
                    .flatten()
                    .map(size)
                    .sum()
            })
            .collect();
        let mut work = 0usize;
        for (fi, from) in m.modes.iter().enumerate() {
            for (gi, g) in from.guards.iter().enumerate() {
                let Action::Transition { next, reset } = g.action else {
                    continue;
                };
                let r = reset.map(|r| &m.resets[r]);
                let binding = if r.is_some_and(|r| r.swap_legs) {
                    after_swap
                } else {
                    values
                };
                for (hi, h) in m.modes[next].guards.iter().enumerate() {
                    let gd = spec.modes[next].get_ref().guards[hi].get_ref();
                    if gd.starts_at_zero || seen.contains(&(next, hi)) {
                        continue;
                    }
                    work += SAMPLES
                        * (size(&h.function)
                            + size(&g.function)
                            + reset.map_or(0, |r| reset_size[r]));
                    if work > MAX_WARNING_WORK {
                        return out;
                    }
                    if zero_on_surface(&h.function, &g.function, r, m, values, binding) {
                        seen.insert((next, hi));
                        out.push(self.warning(
                            gd.when.span().start,
                            format!("modes[{next}].guards[{hi}].when"),
                            WarningKind::GuardZeroAtStart {
                                mode: m.modes[next].name.clone(),
                                guard: h.name.clone(),
                                from: format!("{}.{}", m.modes[fi].name, from.guards[gi].name),
                            },
                        ));
                    }
                }
            }
        }
        out
    }
}

/// Positions after reset `r` at positions `q`: `set` then `map`, each evaluated from the
/// positions before it, simultaneously, with the constants before any leg swap; `None` where
/// an expression cannot be evaluated.
fn reset_positions(
    r: &super::Reset,
    m: &Model,
    before: &HashMap<String, f64>,
    q: &[f64],
) -> Option<Vec<f64>> {
    let mut q = q.to_vec();
    for v in [&r.set, &r.map].into_iter().flatten() {
        let at = |s: &str| {
            before
                .get(s)
                .copied()
                .or_else(|| m.coords.iter().position(|c| c.name == s).map(|i| q[i]))
        };
        let next: Vec<f64> = v.iter().map(|e| e.eval(&at).ok()).collect::<Option<_>>()?;
        q = next;
    }
    Some(q)
}

/// Whether guard `h` of the next mode is identically zero just after a transition from a
/// state on `g = 0` through reset `r`: at random states, `h` after the reset vanishes, or is
/// a constant multiple of `g` (so it vanishes wherever `g` does). Constants of `g` and of the
/// reset take `before`, those of `h` `after` (the binding after a leg swap). After a reset,
/// `h`'s velocities are drawn independently of `g`'s (an impact changes them). Samples where
/// either cannot be evaluated are skipped; fewer than three valid samples decide nothing.
fn zero_on_surface(
    h: &Expr,
    g: &Expr,
    r: Option<&super::Reset>,
    m: &Model,
    before: &HashMap<String, f64>,
    after: &HashMap<String, f64>,
) -> bool {
    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        // xorshift64*, uniform in [-1, 1).
        rng ^= rng >> 12;
        rng ^= rng << 25;
        rng ^= rng >> 27;
        (rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    };
    let (mut zero, mut proportional, mut ratio, mut valid) = (true, true, None::<f64>, 0);
    for _ in 0..SAMPLES {
        let q: Vec<f64> = (0..m.nq()).map(|_| 0.5 * next()).collect();
        let qd: Vec<f64> = (0..m.nq()).map(|_| next()).collect();
        let fresh: Vec<f64> = (0..m.nq()).map(|_| next()).collect();
        let (q_plus, qd_plus) = match r {
            None => (Some(q.clone()), &qd),
            Some(r) => (reset_positions(r, m, before, &q), &fresh),
        };
        let Some(q_plus) = q_plus else { continue };
        let value = |consts: &HashMap<String, f64>, q: &[f64], qd: &[f64], s: &str| {
            consts.get(s).copied().or_else(|| match m.symbols.get(s) {
                Some(SymKind::Coord(i)) => Some(q[*i]),
                Some(SymKind::Vel(i)) => Some(qd[*i]),
                _ => None,
            })
        };
        let hv = h.eval(&|s| value(after, &q_plus, qd_plus, s));
        let gv = g.eval(&|s| value(before, &q, &qd, s));
        let (Ok(hv), Ok(gv)) = (hv, gv) else { continue };
        if !hv.is_finite() || !gv.is_finite() {
            continue;
        }
        valid += 1;
        zero &= hv.abs() <= ZERO_TOL;
        if gv.abs() <= ZERO_TOL {
            proportional &= hv.abs() <= ZERO_TOL;
        } else {
            let k = hv / gv;
            match ratio {
                None => ratio = Some(k),
                Some(k0) => proportional &= (k - k0).abs() <= 1e-8 * (1.0 + k0.abs()),
            }
        }
    }
    valid >= 3 && (zero || (proportional && ratio.is_some_and(|k| k.abs() > ZERO_TOL)))
}
