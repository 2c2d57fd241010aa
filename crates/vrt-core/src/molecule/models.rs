//! The later models of a multi-model file (PDB `MODEL`/`ENDMDL`, mmCIF `pdbx_PDB_model_num`, GRO
//! frames) as frames of the first: each must list the first model's atoms in its order (same
//! count, atom and residue names), else the file is refused naming the line (or row) where
//! they part.

use std::sync::Arc;

use glam::Vec3;

use super::trajectory::{Frame, Trajectory};
use super::Atom;
use crate::LoadErrorKind;

/// A model being read: its number, where it starts (for messages) and its positions.
struct Open {
    model: i64,
    line: usize,
    positions: Vec<Vec3>,
}

/// Frames collected while a reader walks a file.
#[derive(Default)]
pub(crate) struct ModelFrames {
    /// Positions of every later model, in file order.
    done: Vec<Vec<Vec3>>,
    current: Option<Open>,
    /// The line of the last `MODEL` record (a model's atoms take it as their start).
    pending_line: usize,
    /// What a line or row is called in messages ("line", "_atom_site row").
    unit: &'static str,
}

impl ModelFrames {
    pub(crate) fn new(unit: &'static str) -> ModelFrames {
        ModelFrames { unit, ..Default::default() }
    }

    fn unit(&self) -> &'static str {
        if self.unit.is_empty() {
            "line"
        } else {
            self.unit
        }
    }

    /// A `MODEL` record (of any model): closes the model being read.
    pub(crate) fn start(&mut self, _model: i64, line: usize, first_count: usize) -> Result<(), LoadErrorKind> {
        self.close(first_count)?;
        self.pending_line = line;
        Ok(())
    }

    fn close(&mut self, first_count: usize) -> Result<(), LoadErrorKind> {
        if let Some(o) = self.current.take() {
            if o.positions.len() != first_count {
                return Err(LoadErrorKind::BadData(format!(
                    "{} {}: model {} has {} atoms, the first model {first_count}: the models of a multi-model file are frames of one molecule and must have the same atoms",
                    self.unit(),
                    o.line,
                    o.model,
                    o.positions.len()
                )));
            }
            self.done.push(o.positions);
        }
        Ok(())
    }

    /// One atom of a later model: its position and names, checked against the first model's
    /// atom at the same index.
    pub(crate) fn push(&mut self, lineno: usize, model: i64, p: Vec3, name: &[u8], res: &[u8], first: &[Atom]) -> Result<(), LoadErrorKind> {
        if self.current.as_ref().is_some_and(|o| o.model != model) {
            self.close(first.len())?;
        }
        let start = if self.pending_line > 0 { self.pending_line } else { lineno };
        let o = self.current.get_or_insert_with(|| Open { model, line: start, positions: Vec::with_capacity(first.len()) });
        let j = o.positions.len();
        let Some(a) = first.get(j) else {
            return Err(LoadErrorKind::BadData(format!(
                "{} {lineno}: model {model} has more atoms than the first model ({}): the models of a multi-model file are frames of one molecule and must have the same atoms",
                self.unit(),
                first.len()
            )));
        };
        if a.name.as_bytes() != name || a.residue_name.as_bytes() != res {
            return Err(LoadErrorKind::BadData(format!(
                "{} {lineno}: atom {} of model {model} is {} {} but the first model's is {} {}: the models of a multi-model file are frames of one molecule and must have the same atoms in the same order",
                self.unit(),
                j + 1,
                super::quote_short(&String::from_utf8_lossy(res)),
                super::quote_short(&String::from_utf8_lossy(name)),
                super::quote_short(&a.residue_name),
                super::quote_short(&a.name),
            )));
        }
        o.positions.push(p);
        Ok(())
    }

    /// Closes the last model.
    pub(crate) fn finish(&mut self, first_count: usize) -> Result<(), LoadErrorKind> {
        self.close(first_count)
    }

    /// The trajectory of the first model (frame 0) and every later one, each reduced to the
    /// kept atoms `keep` (alternate locations resolved as for the first model); `None` for a
    /// file of one model.
    pub(crate) fn into_trajectory(self, first: &[Atom], keep: &[usize]) -> Option<Arc<Trajectory>> {
        if self.done.is_empty() {
            return None;
        }
        let frame = |all: Vec<Vec3>| Frame { positions: keep.iter().map(|&i| all[i]).collect(), ..Default::default() };
        let mut frames = Vec::with_capacity(self.done.len() + 1);
        frames.push(frame(first.iter().map(|a| a.position).collect()));
        frames.extend(self.done.into_iter().map(frame));
        Some(Arc::new(Trajectory::from_frames(None, frames)))
    }
}
