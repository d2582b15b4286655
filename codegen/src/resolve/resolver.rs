//! The resolver's state: what has been declared so far, and how errors are located.

use std::cell::Cell;
use std::collections::HashMap;
use std::path::PathBuf;

use toml::Spanned;

use crate::error::{LineIndex, Location, SpecError};
use crate::expr::Expr;
use crate::spec::Str;

use super::SymKind;

pub(super) struct Frame {
    pub(super) angle: Expr,
    pub(super) kind: FrameKind,
    pub(super) foot: Option<String>,
}

pub(super) enum FrameKind {
    Rolling {
        origin: (Expr, Expr),
    },
    Joint {
        parent: String,
        pivot: (Expr, Expr),
        child_pivot: (Expr, Expr),
    },
}

pub(super) struct Foot {
    /// Contact point (x, y) in the frame and arc length, as expressions of `t`.
    pub(super) x: Expr,
    pub(super) y: Expr,
    pub(super) arc: Expr,
}

pub(super) struct UserFn {
    pub(super) args: Vec<String>,
    pub(super) body: Expr,
}

pub(super) struct Resolver<'a> {
    /// The generated model type name (CamelCase of the model name), also reserved.
    pub(super) model_type: String,
    pub(super) file: PathBuf,
    pub(super) text: &'a str,
    pub(super) lines: LineIndex,
    /// Every declared or generated name, with where it was declared.
    pub(super) names: HashMap<String, String>,
    pub(super) defs: HashMap<String, Expr>,
    pub(super) functions: HashMap<String, UserFn>,
    pub(super) feet: HashMap<String, Foot>,
    pub(super) frames: HashMap<String, Frame>,
    pub(super) symbols: HashMap<String, SymKind>,
    /// Nodes of every resolved expression so far (bounded by [`MAX_TOTAL_NODES`]).
    pub(super) total_nodes: Cell<usize>,
    /// Every constant at the default parameters, per leg assignment (set once the derived
    /// parameters are resolved; empty before).
    pub(super) defaults: Vec<HashMap<String, f64>>,
    /// Coordinates and velocities of the `[gait] guess` (locked ones 0), with a gait.
    pub(super) state: Option<HashMap<String, f64>>,
    /// The leg names, for messages about the second leg assignment.
    pub(super) legs_names: Option<[String; 2]>,
}

/// What a context admits.
#[derive(Clone, Copy)]
pub(super) struct Allow {
    pub(super) coords: bool,
    pub(super) vels: bool,
}
pub(super) const CONSTS: Allow = Allow {
    coords: false,
    vels: false,
};
pub(super) const CONFIG: Allow = Allow {
    coords: true,
    vels: false,
};
pub(super) const STATE: Allow = Allow {
    coords: true,
    vels: true,
};

impl Resolver<'_> {
    pub(super) fn loc(&self, offset: usize) -> Location {
        self.lines.locate(offset)
    }

    pub(super) fn err_at(&self, offset: usize, key: &str, message: impl Into<String>) -> SpecError {
        SpecError {
            file: self.file.clone(),
            location: self.loc(offset),
            key: key.to_string(),
            message: message.into(),
        }
    }

    pub(super) fn err<T>(
        &self,
        s: &Spanned<T>,
        key: &str,
        message: impl Into<String>,
    ) -> SpecError {
        self.err_at(s.span().start, key, message)
    }
}

pub(super) fn doc(d: &Option<Str>) -> String {
    d.as_ref().map(|s| s.get_ref().clone()).unwrap_or_default()
}
