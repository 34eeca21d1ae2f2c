//! The resolution contract in the pipeline: lingo-core's grid choice ([`lingo_core::resolution`])
//! with the range the model's frame supports (`lingo.frame.range`,
//! [`crate::ModelMetadata::scene_range`]) and the messages the front ends print
//! (docs/ground.md, "Grid and resolution").
//!
//! The network sees positions, so a scene is first **centred**: the frame shift moves the
//! workspace's centre onto the centre of the model's range (zero for the default workspace), and
//! the network's positions are taken there ([`crate::Session::from_boxes_shifted`]); mixtures,
//! grid and goal stay in the caller's frame. The goal thus does not depend on where the scene
//! frame's origin is, and the range limits the workspace's size, not its position.

use lingo_core::{Aabb, Grid, Point, ResolutionError, Vector, choose_grid};

pub use lingo_core::resolution::{COARSE_FRACTION, DEFAULT_CELL_SIZE, GridReport, MAX_CELLS, Resolution};

use super::PipelineError;
use crate::ModelMetadata;

/// The warning a front end prints for a coarse grid, `None` when the grid is fine.
pub fn warning(r: &GridReport) -> Option<String> {
    r.coarse.then(|| {
        format!(
            "grid cells are {:.4} x {:.4} m, more than {} of the smallest object (#{}, {:.4} m): \
             the goal is only as precise as a cell; ask for smaller cells",
            r.cell_size[0], r.cell_size[1], COARSE_FRACTION, r.smallest_id, r.smallest_object
        )
    })
}

/// The scene-frame box `[min, max]` as text, for messages.
pub(crate) fn show_box(b: &Aabb) -> String {
    format!("[{}, {}] .. [{}, {}] m", b.min().x, b.min().y, b.max().x, b.max().y)
}

/// The frame shift for `workspace`: the range's centre minus the workspace's (metres).
pub fn frame_shift(workspace: Aabb, meta: &ModelMetadata) -> Vector {
    let (lo, hi) = meta.scene_range();
    let (w0, w1) = (workspace.min(), workspace.max());
    Vector::new((lo[0] + hi[0]) / 2.0 - (w0.x + w1.x) / 2.0, (lo[1] + hi[1]) / 2.0 - (w0.y + w1.y) / 2.0)
}

/// Checks `workspace` against the model's frame range (centred, see the module docs) and
/// chooses the grid for `resolution`; `objects` are the scene's boxes with their ids (at least
/// one). Returns the grid, its report and the frame shift.
pub(crate) fn choose(
    workspace: Aabb,
    resolution: Resolution,
    meta: &ModelMetadata,
    objects: &[(u32, Aabb)],
) -> Result<(Grid, GridReport, Vector), PipelineError> {
    let (lo, hi) = meta.scene_range();
    let shift = frame_shift(workspace, meta);
    // The range as seen from the caller's frame: centred on the workspace.
    let range = Aabb::new(Point::new(lo[0] - shift.x, lo[1] - shift.y), Point::new(hi[0] - shift.x, hi[1] - shift.y))
        .map_err(|e| PipelineError::Geometry(format!("the model's lingo.frame.range: {e}")))?;
    let size = [hi[0] - lo[0], hi[1] - lo[1]];
    let chosen = choose_grid(workspace, resolution, range, objects.iter().copied()).map_err(|e| match e {
        ResolutionError::OutOfRange => PipelineError::WorkspaceOutOfRange { workspace, range: size },
        ResolutionError::BadCellSize => match resolution {
            Resolution::CellSize(c) => PipelineError::BadCellSize(c),
            Resolution::Cells(..) => PipelineError::Geometry(e.to_string()),
        },
        ResolutionError::CellsTooCoarse(report) => PipelineError::CellsTooCoarse { workspace, report },
        ResolutionError::NoObjects => PipelineError::NoObjects,
        ResolutionError::BadCells => match resolution {
            Resolution::Cells(x, y) => PipelineError::Geometry(format!("the grid {x}x{y}: {e}")),
            Resolution::CellSize(_) => PipelineError::Geometry(e.to_string()),
        },
        other => PipelineError::Geometry(format!("the grid over the workspace {}: {other}", show_box(&workspace))),
    })?;
    Ok((chosen.0, chosen.1, shift))
}

#[cfg(test)]
mod tests {
    use lingo_core::Vector;

    use super::*;

    fn meta() -> ModelMetadata {
        ModelMetadata {
            format_version: 1,
            encoder_id: "enc".into(),
            encoder_dim: 4,
            d_state: 50,
            d_h: None,
            frame_scale: [2.0, 2.0],
            frame_offset: [-1.0, -0.5],
            metres_per_unit: 0.5,
            edge_predicates: vec!["near".into()],
            frame_range: crate::DEFAULT_FRAME_RANGE,
            node_geom: false,
            all: Default::default(),
        }
    }

    fn ws(x0: f32, y0: f32, x1: f32, y1: f32) -> Aabb {
        Aabb::new(Point::new(x0, y0), Point::new(x1, y1)).unwrap()
    }

    fn cube(id: u32, side: f32) -> (u32, Aabb) {
        (id, Aabb::from_center_size(Point::new(0.4, 0.3), Vector::new(side, side)).unwrap())
    }

    #[test]
    fn the_messages_name_the_workspace_the_cells_and_the_limit() {
        let objects = [cube(7, 0.04)];
        let table = ws(0.0, 0.0, 1.0, 0.5);
        let (_, r, shift) = choose(table, Resolution::default(), &meta(), &objects).unwrap();
        assert!(warning(&r).is_none());
        // The default table is where the range is centred: no shift, to the bit.
        assert_eq!((shift.x.to_bits(), shift.y.to_bits()), (0, 0));
        // Any origin: a table 1.5 m x 0.6 m with its corner at (10, -4) m is centred.
        let far = ws(10.0, -4.0, 11.5, -3.4);
        let (_, _, shift) = choose(far, Resolution::default(), &meta(), &[(1, far)]).unwrap();
        assert!((shift.x + 10.25).abs() < 1e-5 && (shift.y - 3.95).abs() < 1e-5, "{shift:?}");
        let (_, r, _) = choose(table, Resolution::Cells(64, 32), &meta(), &objects).unwrap();
        let w = warning(&r).unwrap();
        assert!(w.contains("#7") && w.contains("0.0156 x 0.0156 m"), "{w}");
        let e = choose(table, Resolution::Cells(16, 8), &meta(), &objects).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("0.0625 x 0.0625 m (16 x 8)") && m.contains("#7") && m.contains("0.0400 m"), "{m}");
        let e = choose(ws(-1e6, -1e6, 1e6, 1e6), Resolution::default(), &meta(), &objects).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("[-1000000, -1000000] .. [1000000, 1000000] m"), "{m}");
        assert!(m.contains("2000000 x 2000000 m") && m.contains("2 x 1 m") && m.contains("lingo.frame.range"), "{m}");
        // 2.1 m wide is too wide wherever it is; 2 m x 1 m anywhere is not.
        assert!(choose(ws(5.0, 5.0, 7.1, 5.5), Resolution::default(), &meta(), &objects).is_err());
        assert!(choose(ws(5.0, 5.0, 7.0, 6.0), Resolution::default(), &meta(), &[(1, ws(5.5, 5.5, 5.6, 5.6))]).is_ok());
        let e = choose(table, Resolution::CellSize(-1.0), &meta(), &objects).unwrap_err();
        assert!(matches!(e, PipelineError::BadCellSize(_)) && e.to_string().contains("-1"));
        let e = choose(table, Resolution::Cells(0, 3), &meta(), &objects).unwrap_err();
        assert!(e.to_string().contains("the grid 0x3"), "{e}");
    }
}
