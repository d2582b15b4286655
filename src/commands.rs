//! Command implementations: output formatting around [`crate::app`].

use std::io::Write;

use gaitlab_runtime::gait::{SectionPoint, section_state};
use gaitlab_runtime::hybrid::{EventRecord, HybridState, Observer, Segment, SimOptions, Simulator};
use gaitlab_runtime::model::Model;
use gaitlab_runtime::ode::DenseStep;
use gaitlab_runtime::walker::Walker;

use crate::app::{self, AppError, WalkOptions};
use crate::models::{self, ModelVisitor};

fn leg_name(info: &gaitlab_runtime::model::ModelInfo, leg: usize) -> &'static str {
    info.legs.map(|l| l.names[leg]).unwrap_or(["A", "B"][leg])
}

struct Walk<'a> {
    sets: &'a [String],
    opts: &'a WalkOptions,
    json: bool,
    out: &'a mut dyn Write,
}

impl ModelVisitor for Walk<'_> {
    type Output = Result<(), AppError>;
    fn visit<M: Model>(self, m: M) -> Result<(), AppError> {
        let info = m.info();
        let params = app::parameters(info, self.sets)?;
        let walker = Walker::new(m, params)?;
        let gait = app::find_gait(&walker, self.opts)?;
        let report = app::report(&walker, &gait);
        let out = self.out;
        if self.json {
            let s =
                serde_json::to_string_pretty(&report).map_err(|e| AppError::Io(e.to_string()))?;
            let _ = writeln!(out, "{s}");
            return Ok(());
        }
        let _ = writeln!(out, "{} — {}", info.name, info.title);
        let ps: Vec<String> = info
            .parameters
            .iter()
            .zip(&walker.params)
            .map(|(p, v)| {
                format!(
                    "{} = {}{}",
                    p.name,
                    v,
                    if p.unit == "1" || p.unit.is_empty() {
                        String::new()
                    } else {
                        format!(" {}", p.unit)
                    }
                )
            })
            .collect();
        let _ = writeln!(out, "parameters: {}", ps.join(", "));
        let maxm = gait
            .multipliers
            .iter()
            .map(|(a, b)| a.hypot(*b))
            .fold(0.0, f64::max);
        let _ = writeln!(
            out,
            "periodic gait: period {}, {} (largest Floquet multiplier modulus {:.6}); found by {}",
            gait.period,
            if gait.stable { "stable" } else { "UNSTABLE" },
            maxm,
            gait.method
        );
        let g = info.gait.unwrap();
        let section = &info.modes[g.section.0].guards[g.section.1];
        let _ = writeln!(
            out,
            "fixed point (just after `{}`, leg {} in stance):",
            section.name,
            leg_name(info, 0)
        );
        for (k, v) in &report.fixed_point {
            let _ = writeln!(out, "  {k:>14} = {:>14.9}", v.as_f64().unwrap());
        }
        let fl: Vec<String> = gait
            .multipliers
            .iter()
            .map(|(a, b)| {
                if b.abs() > 1e-12 {
                    format!("{a:.6}{b:+.6}i")
                } else {
                    format!("{a:.6}")
                }
            })
            .collect();
        let _ = writeln!(out, "Floquet multipliers: {}", fl.join(", "));
        let _ = writeln!(
            out,
            "\n{:>4} {:>4} {:>15} {:>13} {:>15} {:>15} {:>11} {:>15}",
            "step",
            "leg",
            "interleg [deg]",
            "step time [s]",
            "stance time [s]",
            "step length [m]",
            "speed [m/s]",
            "energy lost [%]"
        );
        for (i, s) in gait.steps.iter().enumerate() {
            let _ = writeln!(
                out,
                "{:>4} {:>4} {:>15.4} {:>13.5} {:>15.5} {:>15.5} {:>11.5} {:>15.4}",
                i + 1,
                s.stance_leg,
                s.interleg_angle.to_degrees(),
                s.step_time,
                s.stance_time,
                s.step_length,
                s.speed,
                100.0 * s.energy_loss_fraction
            );
        }
        Ok(())
    }
}

/// `gaitlab walk`.
pub fn walk(
    name: &str,
    sets: &[String],
    opts: &WalkOptions,
    json: bool,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    models::visit(
        name,
        Walk {
            sets,
            opts,
            json,
            out,
        },
    )
    .expect("resolved model")
}

/// CSV sampling of the trajectory at a fixed interval.
struct Sampler<'a> {
    dt: f64,
    next: f64,
    rows: &'a mut dyn Write,
    err: Option<std::io::Error>,
    y: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl<M: Model> Observer<M> for Sampler<'_> {
    const SEGMENTS: bool = true;
    fn segment(&mut self, seg: &Segment<'_, M>, dense: &DenseStep) {
        let n = seg.walker.nq();
        self.y.resize(dense.dim(), 0.0);
        self.q.resize(n, 0.0);
        self.qd.resize(n, 0.0);
        while self.next <= dense.t1() + 1e-12 {
            let t = self.next.max(dense.t0());
            dense.eval(t, &mut self.y);
            seg.full_state(&self.y, &mut self.q, &mut self.qd);
            let (k, v) = seg.walker.energies(seg.legs, &self.q, &self.qd);
            let mut line = format!("{t:.9}");
            for x in self.q.iter().chain(&self.qd) {
                line.push_str(&format!(",{x:.12e}"));
            }
            let info = seg.walker.info;
            line.push_str(&format!(
                ",{k:.12e},{v:.12e},{:.12e},{},{},{}\n",
                k + v,
                leg_name(info, seg.legs.stance_leg()),
                seg.step,
                info.modes[seg.mode].name
            ));
            if let Err(e) = self.rows.write_all(line.as_bytes()) {
                self.err = Some(e);
            }
            self.next += self.dt;
        }
    }
}

struct Simulate<'a> {
    sets: &'a [String],
    opts: &'a SimOptions,
    steps: usize,
    csv: Option<&'a str>,
    dt: f64,
    quiet: bool,
    out: &'a mut dyn Write,
}

impl ModelVisitor for Simulate<'_> {
    type Output = Result<(), AppError>;
    fn visit<M: Model>(self, m: M) -> Result<(), AppError> {
        let info = m.info();
        let params = app::parameters(info, self.sets)?;
        let walker = Walker::new(m, params)?;
        let start: SectionPoint = app::guess_point(&walker)?;
        let mut st: HybridState = section_state(&walker, &start, info.guess_q);
        let mut sim = Simulator::new(&walker, self.opts.clone());
        let out = self.out;
        if !(self.dt > 0.0) {
            return Err(AppError::Spec("--dt must be positive".into()));
        }
        let mut file = match self.csv {
            Some(path) => {
                let f = std::fs::File::create(path)
                    .map_err(|e| AppError::Io(format!("cannot create {path}: {e}")))?;
                let mut w = std::io::BufWriter::new(f);
                let mut header = String::from("time");
                for c in info.coordinates {
                    header.push(',');
                    header.push_str(c.name);
                }
                for c in info.coordinates {
                    header.push_str(&format!(",{}_dot", c.name));
                }
                header.push_str(
                    ",kinetic_energy,potential_energy,total_energy,stance_leg,step,mode\n",
                );
                w.write_all(header.as_bytes())
                    .map_err(|e| AppError::Io(e.to_string()))?;
                Some(w)
            }
            None => None,
        };
        if !self.quiet {
            let _ = writeln!(
                out,
                "{:>5} {:>4} {:>11} {:>11} {:>15} {:>13}",
                "step", "leg", "t [s]", "step [s]", "interleg [deg]", "energy [J]"
            );
        }
        let gait = info.gait.unwrap();
        let mut t_prev = 0.0;
        for _ in 0..self.steps {
            let leg = st.legs.stance_leg();
            let result = match file.as_mut() {
                Some(w) => {
                    let mut s = Sampler {
                        dt: self.dt,
                        next: st.t,
                        rows: w,
                        err: None,
                        y: vec![],
                        q: vec![],
                        qd: vec![],
                    };
                    // Continue the sampling grid across steps.
                    s.next = (st.t / self.dt).ceil() * self.dt;
                    let r = sim.step(&mut st, &mut s);
                    if let Some(e) = s.err {
                        return Err(AppError::Io(e.to_string()));
                    }
                    r
                }
                None => sim.step(&mut st, &mut gaitlab_runtime::hybrid::Quiet),
            };
            let events: Vec<EventRecord> = match result {
                Ok(ev) => ev,
                Err(e) => {
                    if let Some(w) = file.as_mut() {
                        let _ = w.flush();
                    }
                    return Err(AppError::Gait(e.into()));
                }
            };
            let last = events.last().unwrap();
            let b = walker.bound(last.legs);
            let interleg =
                walker
                    .model
                    .scalar(gait.interleg_angle, b, &last.q_minus, &last.qd_minus);
            let (k, v) = walker.energies(st.legs, &st.q, &st.qd);
            if !self.quiet {
                let _ = writeln!(
                    out,
                    "{:>5} {:>4} {:>11.5} {:>11.5} {:>15.4} {:>13.6}",
                    st.step,
                    leg_name(info, leg),
                    st.t,
                    st.t - t_prev,
                    interleg.to_degrees(),
                    k + v
                );
            }
            t_prev = st.t;
        }
        if let Some(mut w) = file {
            w.flush().map_err(|e| AppError::Io(e.to_string()))?;
        }
        let _ = writeln!(
            out,
            "final state after {} steps (t = {:.6} s, leg {} in stance):",
            self.steps,
            st.t,
            leg_name(info, st.legs.stance_leg())
        );
        for (i, c) in info.coordinates.iter().enumerate() {
            let _ = writeln!(
                out,
                "  {:>14} = {:>16.10}   {:>14} = {:>16.10}",
                c.name,
                st.q[i],
                format!("{}_dot", c.name),
                st.qd[i]
            );
        }
        Ok(())
    }
}

/// `gaitlab simulate`.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    name: &str,
    sets: &[String],
    opts: &SimOptions,
    steps: usize,
    csv: Option<&str>,
    dt: f64,
    quiet: bool,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    models::visit(
        name,
        Simulate {
            sets,
            opts,
            steps,
            csv,
            dt,
            quiet,
            out,
        },
    )
    .expect("resolved model")
}
