//! Frame selection ([`crate::Config::frames`]): the model the emitter sees when only some
//! frames get code.
//!
//! The emitter is given a copy of the model that holds only the selected frames, in the spec's
//! order, each frame's `parent` moved up to its nearest selected ancestor. Everything a frame's
//! functions are computed from (its screw path and home pose, the joints) is unchanged, so a
//! straight-line frame gets the same code as in the full module. A deep frame that would be
//! composed from an ancestor ([`crate::emit::compose`]) is composed from its nearest *selected*
//! ancestor whose path is a prefix of its own, or written straight-line when there is none: the
//! planner only ever sees selected frames, so it cannot call a function that was not emitted.

use crate::config::Error;
use poekin_model::model::Model;

/// The model restricted to the frames named in `names`, and the selected frames' indices in
/// `model.frames` (ascending: the generated `FRAMES` keep the spec's order whatever the order
/// of `names`).
pub(crate) fn select(model: &Model, names: &[String]) -> Result<(Model, Vec<usize>), Error> {
    let file = &model.file;
    let problem = |problem: String| Error::FrameSelection {
        file: file.clone(),
        problem,
    };
    if names.is_empty() {
        return Err(problem(
            "no frames selected: a module needs at least its default frame".into(),
        ));
    }
    let mut chosen = vec![false; model.frames.len()];
    for name in names {
        let f = model.frame_index(name).ok_or_else(|| Error::UnknownFrame {
            file: file.clone(),
            frame: name.clone(),
            known: model.frame_names(),
        })?;
        if std::mem::replace(&mut chosen[f], true) {
            return Err(problem(format!("frame {name:?} is listed twice")));
        }
    }
    let default = &model.frames[model.default_frame].name;
    if !chosen[model.default_frame] {
        return Err(problem(format!(
            "the spec's default frame {default:?} is not selected, but the generated DEFAULT_FRAME \
             must be one of the generated FRAMES: add {default:?}"
        )));
    }
    let selected: Vec<usize> = (0..model.frames.len()).filter(|&f| chosen[f]).collect();
    let new_index = |f: usize| selected.binary_search(&f).ok();
    let mut sub = model.clone();
    sub.frames = selected
        .iter()
        .map(|&f| {
            let mut frame = model.frames[f].clone();
            let mut parent = frame.parent;
            while let Some(p) = parent {
                if chosen[p] {
                    break;
                }
                parent = model.frames[p].parent;
            }
            frame.parent = parent.and_then(new_index);
            frame
        })
        .collect();
    sub.default_frame = new_index(model.default_frame).expect("the default frame is selected");
    if let Some(dynamics) = &mut sub.dynamics {
        for (b, body) in dynamics.bodies.iter_mut().enumerate() {
            body.frame = new_index(body.frame).ok_or_else(|| {
                problem(format!(
                    "dynamics.bodies[{b}] hangs on frame {:?}, which is not selected: the model \
                     given to the emitters must keep every body's frame; add it",
                    model.frames[body.frame].name
                ))
            })?;
        }
    }
    Ok((sub, selected))
}
