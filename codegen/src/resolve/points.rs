//! `[points]` (docs/spec.md 4.15): named points, also usable as `<point>_x` and `<point>_y`.

use crate::error::SpecError;
use crate::spec::Spec;

use super::Point;
use super::resolver::{Resolver, doc};

impl Resolver<'_> {
    /// Every point (defining NAME_x and NAME_y for later use).
    pub(super) fn points(&mut self, spec: &Spec) -> Result<Vec<Point>, SpecError> {
        let mut points = Vec::new();
        for (name, decl) in &spec.points {
            let key = format!("points.{}", name.get_ref());
            self.declare(name, &key, "a point")?;
            let d = decl.get_ref();
            let (x, y) = self.position(decl, &key, &d.frame, &d.at, &d.x, &d.y, &d.contact)?;
            for (suffix, e) in [("x", &x), ("y", &y)] {
                let n = format!("{}_{suffix}", name.get_ref());
                self.declare_generated(&n, name, &key, "a point coordinate")?;
                self.defs.insert(n, e.clone());
            }
            points.push(Point {
                name: name.get_ref().clone(),
                doc: doc(&d.doc),
                x,
                y,
            });
        }
        Ok(points)
    }
}
