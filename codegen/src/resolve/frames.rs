//! `[frames]` (docs/spec.md 4.9): rolling frames (thesis 3.7) and jointed frames (thesis 3.10).

use crate::error::SpecError;
use crate::spec::Spec;

use super::resolver::{CONFIG, Frame, FrameKind, Resolver};

impl Resolver<'_> {
    /// Every frame (a frame may only refer to earlier frames), declaring its absolute angle
    /// `<frame>_angle`.
    pub(super) fn frames(&mut self, spec: &Spec) -> Result<(), SpecError> {
        for (name, decl) in &spec.frames {
            let key = format!("frames.{}", name.get_ref());
            self.declare(name, &key, "a frame")?;
            let d = decl.get_ref();
            let angle = self.expr(&d.angle, &format!("{key}.angle"), CONFIG)?;
            let foot = match &d.foot {
                Some(f) if self.feet.contains_key(f.get_ref()) => Some(f.get_ref().clone()),
                Some(f) => {
                    return Err(self.err(
                        f,
                        &format!("{key}.foot"),
                        format!("unknown foot `{}`", f.get_ref()),
                    ));
                }
                None => None,
            };
            let kind = if d.rolls {
                for (field, v) in [("pivot", &d.pivot), ("child_pivot", &d.child_pivot)] {
                    if let Some(v) = v {
                        return Err(self.err(v, &format!("{key}.{field}"), format!("`{field}` applies to jointed frames; a rolling frame is placed by `origin`")));
                    }
                }
                if foot.is_none() {
                    return Err(self.err(decl, &key, "a rolling frame needs a `foot`"));
                }
                if d.parent.is_some() {
                    return Err(self.err(
                        decl,
                        &key,
                        "a rolling frame rolls on the ground and has no `parent`",
                    ));
                }
                let o = d.origin.as_ref().ok_or_else(|| {
                    self.err(decl, &key, "a rolling frame needs `origin = [x, y]`")
                })?;
                FrameKind::Rolling {
                    origin: self.pair(o, &format!("{key}.origin"), CONFIG)?,
                }
            } else {
                if let Some(o) = &d.origin {
                    return Err(self.err(o, &format!("{key}.origin"), "`origin` applies to rolling frames; a jointed frame is placed by `pivot` and `child_pivot`"));
                }
                let p = d.parent.as_ref().ok_or_else(|| {
                    self.err(
                        decl,
                        &key,
                        "a frame needs either `rolls = true` or a `parent`",
                    )
                })?;
                let parent = self.frame_ref(p, &format!("{key}.parent"))?;
                let pv = d.pivot.as_ref().ok_or_else(|| {
                    self.err(
                        decl,
                        &key,
                        "a jointed frame needs `pivot = [x, y]` (in the parent frame)",
                    )
                })?;
                let cp = d.child_pivot.as_ref().ok_or_else(|| {
                    self.err(
                        decl,
                        &key,
                        "a jointed frame needs `child_pivot = [x, y]` (in this frame)",
                    )
                })?;
                FrameKind::Joint {
                    parent,
                    pivot: self.pair(pv, &format!("{key}.pivot"), CONFIG)?,
                    child_pivot: self.pair(cp, &format!("{key}.child_pivot"), CONFIG)?,
                }
            };
            self.frames
                .insert(name.get_ref().clone(), Frame { angle, kind, foot });
            let abs = self.frame_angle(name.get_ref());
            let abs = self.finish_at(
                abs,
                self.content_start(&d.angle),
                &format!("{key}.angle"),
                &[],
            )?;
            let aname = format!("{}_angle", name.get_ref());
            self.declare_generated(&aname, name, &key, "the absolute angle of a frame")?;
            self.defs.insert(aname, abs);
        }
        Ok(())
    }
}
