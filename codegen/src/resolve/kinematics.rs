//! Planar kinematics of frames, feet and positions (thesis 3.7, 3.10, 3.25–3.26): points in a
//! frame placed in the slope frame.

use toml::Spanned;

use crate::error::SpecError;
use crate::expr::Expr;
use crate::spec::Str;

use super::MAX_NODES;
use super::resolver::{Allow, CONFIG, FrameKind, Resolver};

impl Resolver<'_> {
    pub(super) fn pair(
        &self,
        v: &Spanned<Vec<Str>>,
        key: &str,
        allow: Allow,
    ) -> Result<(Expr, Expr), SpecError> {
        if v.get_ref().len() != 2 {
            return Err(self.err(
                v,
                key,
                format!(
                    "expected two expressions [x, y], found {}",
                    v.get_ref().len()
                ),
            ));
        }
        Ok((
            self.expr(&v.get_ref()[0], &format!("{key}[0]"), allow)?,
            self.expr(&v.get_ref()[1], &format!("{key}[1]"), allow)?,
        ))
    }

    /// Position in the slope frame of point `p` given in frame `f`; errors (too large a
    /// result) are reported at byte `at` with key `key`.
    pub(super) fn frame_point(
        &self,
        f: &str,
        p: (Expr, Expr),
        at: usize,
        key: &str,
    ) -> Result<(Expr, Expr), SpecError> {
        let fr = &self.frames[f];
        let phi = self.frame_angle(f);
        let (c, s) = (
            Expr::call("cos", vec![phi.clone()]),
            Expr::call("sin", vec![phi.clone()]),
        );
        // Rotation of the thesis (3.7, 3.10): (px, py) -> (px cos φ + py sin φ, -px sin φ + py cos φ).
        let rot = |px: Expr, py: Expr| {
            (
                Expr::add(
                    Expr::mul(px.clone(), c.clone()),
                    Expr::mul(py.clone(), s.clone()),
                ),
                Expr::add(
                    Expr::neg(Expr::mul(px, s.clone())),
                    Expr::mul(py, c.clone()),
                ),
            )
        };
        let (x, y) = match &fr.kind {
            FrameKind::Rolling { origin } => {
                let (cx, cy, arc) = self.foot_at(f, &phi, at, key)?;
                let (rx, ry) = rot(Expr::sub(p.0, cx), Expr::sub(p.1, cy));
                (
                    Expr::add(Expr::add(origin.0.clone(), arc), rx),
                    Expr::add(origin.1.clone(), ry),
                )
            }
            FrameKind::Joint {
                parent,
                pivot,
                child_pivot,
            } => {
                let (px, py) = self.frame_point(parent, pivot.clone(), at, key)?;
                let (rx, ry) = rot(
                    Expr::sub(p.0, child_pivot.0.clone()),
                    Expr::sub(p.1, child_pivot.1.clone()),
                );
                (Expr::add(px, rx), Expr::add(py, ry))
            }
        };
        self.bounded(&x, at, key)?;
        self.bounded(&y, at, key)?;
        Ok((x, y))
    }

    /// The foot of frame `f` at contact angle `phi`: contact point (x, y) in the frame and arc
    /// length, bounded in size.
    pub(super) fn foot_at(
        &self,
        f: &str,
        phi: &Expr,
        at: usize,
        key: &str,
    ) -> Result<(Expr, Expr, Expr), SpecError> {
        let fr = &self.frames[f];
        let foot = &self.feet[fr.foot.as_ref().expect("rolling frames have feet")];
        let sub = |e: &Expr| {
            let mut budget = MAX_NODES;
            e.substitute_within(&|s| (s == "t").then_some(phi), &mut budget)
                .map_err(|_| {
                    self.too_large(at, key, &format!(" when the foot of frame `{f}` is placed"))
                })
        };
        Ok((sub(&foot.x)?, sub(&foot.y)?, sub(&foot.arc)?))
    }

    /// Absolute angle of frame `f` from the slope normal.
    pub(super) fn frame_angle(&self, f: &str) -> Expr {
        let fr = &self.frames[f];
        match &fr.kind {
            FrameKind::Rolling { .. } => fr.angle.clone(),
            FrameKind::Joint { parent, .. } => {
                Expr::add(self.frame_angle(parent), fr.angle.clone())
            }
        }
    }

    /// Contact point of the foot of frame `f` (thesis 3.25–3.26).
    pub(super) fn contact_point(
        &self,
        f: &str,
        at: usize,
        key: &str,
    ) -> Result<Option<(Expr, Expr)>, SpecError> {
        if self.frames[f].foot.is_none() {
            return Ok(None);
        }
        let phi = self.frame_angle(f);
        let (x, y, _) = self.foot_at(f, &phi, at, key)?;
        self.frame_point(f, (x, y), at, key).map(Some)
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn position<T>(
        &self,
        decl: &Spanned<T>,
        key: &str,
        frame: &Option<Str>,
        at: &Option<Spanned<Vec<Str>>>,
        x: &Option<Str>,
        y: &Option<Str>,
        contact: &Option<Str>,
    ) -> Result<(Expr, Expr), SpecError> {
        match (frame, at, x, y, contact) {
            (Some(f), Some(a), None, None, None) => {
                let fkey = format!("{key}.frame");
                let f_name = self.frame_ref(f, &fkey)?;
                let p = self.pair(a, &format!("{key}.at"), CONFIG)?;
                let at = self.content_start(f);
                let (x, y) = self.frame_point(&f_name, p, at, &fkey)?;
                Ok((self.finish_at(x, at, &fkey, &[])?, self.finish_at(y, at, &fkey, &[])?))
            }
            (None, None, Some(x), Some(y), None) => Ok((self.expr(x, &format!("{key}.x"), CONFIG)?, self.expr(y, &format!("{key}.y"), CONFIG)?)),
            (None, None, None, None, Some(c)) => {
                let ckey = format!("{key}.contact");
                let f = self.frame_ref(c, &ckey)?;
                let at = self.content_start(c);
                let (x, y) = self.contact_point(&f, at, &ckey)?.ok_or_else(|| self.err(c, &ckey, format!("frame `{f}` has no foot")))?;
                Ok((self.finish_at(x, at, &ckey, &[])?, self.finish_at(y, at, &ckey, &[])?))
            }
            _ => Err(self.err(decl, key, "give the position as `frame` + `at = [x, y]`, or as `x` and `y`, or (points) as `contact = \"frame\"`")),
        }
    }
}
