//! The resolution contract in the pipeline: lingo-core's grid choice ([`lingo_core::resolution`])
//! with the range the model's frame supports (`lingo.frame.range`,
//! [`crate::ModelMetadata::scene_range`]) and the messages the front ends print
//! (docs/guides/ground.md, "Grid and resolution").
//!
//! The network sees positions, so a scene is first **centred**: the frame shift moves the
//! workspace's centre onto the centre of the model's range (zero for the default workspace), and
//! the network's positions are taken there ([`crate::Session::from_boxes_shifted`]); mixtures,
//! grid and goal stay in the caller's frame. The goal thus does not depend on where the scene
//! frame's origin is, and the range limits sizes, not positions.
//!
//! On an axis where the workspace is wider than the range, the network cannot see the whole
//! workspace at once; it needs to see the objects only (the goal's mixtures are centred on them,
//! in the caller's frame, and the grid still covers the whole workspace). On such an axis the
//! shift centres the objects' extent (the union of their boxes) on the range instead, and it is
//! the objects' extent that must fit in the range ([`PipelineError::ObjectsOutOfRange`]). The
//! workspace itself may then be up to [`MAX_WORKSPACE_RANGES`] times the range on each axis
//! (8 m x 4 m for the shipped model); a larger one is refused as a likely unit mistake
//! ([`PipelineError::WorkspaceOutOfRange`]). A workspace that fits the range is centred exactly
//! as before, to the bit.
//!
//! **Any scale.** The network learnt the paper's 1.0 m x 0.5 m table with objects of a few
//! centimetres. A scene it would not see as such a table, a workspace smaller than half the
//! table (a shelf) or one whose objects the centring above cannot bring into the range (a
//! room, a yard, a warehouse), is **scaled** onto the table first: the network sees every
//! length times `1 / tables` ([`tables`]: how many tables the workspace is, its larger ratio
//! to 1.0 m x 0.5 m), and its lengths (mu_d, sigma_d) come back divided by that
//! ([`crate::FrameView`]). Angles do not change under a scale, so the directions are the
//! network's, and "close" and "far" scale with the workspace: close to a car in a 20 m yard is
//! what close to a cup is on the table, times 20. The default cell size is taken in the scaled
//! frame, so the grid has the cells it would have on the table (640 x 320 for a yard twice as
//! long as it is deep); an explicit cell size or cell count is taken as given. Stated
//! distances ("2 m left of the car") stay in metres. Workspaces from [`MIN_TABLES`] to
//! [`MAX_TABLES`] tables are scaled; beyond them a workspace is refused as a likely unit
//! mistake ([`PipelineError::WorkspaceScale`]). Every scene that grounded before without
//! scaling grounds exactly as before, to the bit (scale 1).

use lingo_core::{Aabb, Grid, Point, ResolutionError, Vector, choose_grid};

pub use lingo_core::resolution::{
    COARSE_FRACTION, DEFAULT_CELL_SIZE, GridReport, MAX_CELLS, Resolution,
};

use super::PipelineError;
use crate::{FrameView, ModelMetadata};

/// The table the network learnt (the paper's, lingo-core's default workspace), metres.
pub const TABLE: [f32; 2] = [1.0, 0.5];

/// The smallest workspace lingo grounds, in tables ([`tables`]): 0.1 m x 0.05 m.
pub const MIN_TABLES: f32 = 0.1;

/// The largest workspace lingo grounds, in tables: 200 m x 100 m.
pub const MAX_TABLES: f32 = 200.0;

/// Below this many tables a workspace is scaled up onto the table (module docs).
pub const SCALE_BELOW_TABLES: f32 = 0.5;

/// How many tables `workspace` is: the larger of its width over 1.0 m and its depth over 0.5 m.
pub fn tables(workspace: Aabb) -> f32 {
    let w = workspace.size();
    (w.x / TABLE[0]).max(w.y / TABLE[1])
}

/// `b` scaled by `k` about the origin.
fn scale_box(b: Aabb, k: f32) -> Aabb {
    if k == 1.0 {
        return b;
    }
    let (lo, hi) = (b.min(), b.max());
    Aabb::new(Point::new(k * lo.x, k * lo.y), Point::new(k * hi.x, k * hi.y)).unwrap_or(b)
}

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

/// How many times the model's range a workspace may be on each axis (the range only has to hold
/// the objects there, see the module docs): beyond it a workspace is taken for a unit mistake.
pub const MAX_WORKSPACE_RANGES: f32 = 4.0;

/// Relative slack on size comparisons, so a range written in decimal still admits its own table
/// (lingo-core's `choose_grid` allows the same).
const SLACK: f32 = 1e-5;

/// Per axis, whether `workspace` is wider than a range of `size` (metres).
fn wider(workspace: Aabb, size: [f32; 2]) -> [bool; 2] {
    let w = workspace.size();
    [w.x > size[0] * (1.0 + SLACK), w.y > size[1] * (1.0 + SLACK)]
}

/// The extent (union of the boxes) of `objects`, `None` when there are none.
fn extent(objects: &[(u32, Aabb)]) -> Option<Aabb> {
    let mut it = objects.iter().map(|o| o.1);
    let first = it.next()?;
    Some(it.fold(first, |a, b| {
        let (lo, hi) = (a.min(), a.max());
        let (l, h) = (b.min(), b.max());
        Aabb::new(
            Point::new(lo.x.min(l.x), lo.y.min(l.y)),
            Point::new(hi.x.max(h.x), hi.y.max(h.y)),
        )
        .unwrap_or(a)
    }))
}

/// The frame shift for `workspace` and its `objects` (metres): per axis, the range's centre
/// minus the workspace's centre, or minus the objects' extent's centre on an axis where the
/// workspace is wider than the range (module docs). Refuses objects spread wider than the range.
pub fn frame_shift(
    workspace: Aabb,
    objects: &[(u32, Aabb)],
    meta: &ModelMetadata,
) -> Result<Vector, PipelineError> {
    let (lo, hi) = meta.scene_range();
    let size = [hi[0] - lo[0], hi[1] - lo[1]];
    let (w0, w1) = (workspace.min(), workspace.max());
    let wide = wider(workspace, size);
    let mut centre = [(w0.x + w1.x) / 2.0, (w0.y + w1.y) / 2.0];
    if (wide[0] || wide[1])
        && let Some(e) = extent(objects)
    {
        let (e0, e1) = (e.min(), e.max());
        let span = [e1.x - e0.x, e1.y - e0.y];
        if (wide[0] && span[0] > size[0] * (1.0 + SLACK))
            || (wide[1] && span[1] > size[1] * (1.0 + SLACK))
        {
            return Err(PipelineError::ObjectsOutOfRange { extent: e, range: size });
        }
        let mid = [(e0.x + e1.x) / 2.0, (e0.y + e1.y) / 2.0];
        for axis in 0..2 {
            if wide[axis] {
                centre[axis] = mid[axis];
            }
        }
    }
    Ok(Vector::new((lo[0] + hi[0]) / 2.0 - centre[0], (lo[1] + hi[1]) / 2.0 - centre[1]))
}

/// The scale the network sees `workspace` at (module docs, "Any scale"): 1 when it is at least
/// [`SCALE_BELOW_TABLES`] tables and the centring alone brings it into the model's range (every
/// scene that grounded before), otherwise `1 / tables`; a workspace outside [`MIN_TABLES`] ..
/// [`MAX_TABLES`] tables (or not finite) is refused.
pub fn frame_scale(
    workspace: Aabb,
    objects: &[(u32, Aabb)],
    meta: &ModelMetadata,
) -> Result<f32, PipelineError> {
    let t = tables(workspace);
    if !(t.is_finite() && (MIN_TABLES * (1.0 - SLACK)..=MAX_TABLES * (1.0 + SLACK)).contains(&t)) {
        return Err(PipelineError::WorkspaceScale { workspace });
    }
    let (lo, hi) = meta.scene_range();
    let size = [hi[0] - lo[0], hi[1] - lo[1]];
    let ws = workspace.size();
    let fits = ws.x <= MAX_WORKSPACE_RANGES * size[0] * (1.0 + SLACK)
        && ws.y <= MAX_WORKSPACE_RANGES * size[1] * (1.0 + SLACK)
        && frame_shift(workspace, objects, meta).is_ok();
    Ok(if t >= SCALE_BELOW_TABLES && fits { 1.0 } else { 1.0 / t })
}

/// Checks `workspace` against the model's frame range (scaled and centred, see the module
/// docs) and chooses the grid for `resolution`; `objects` are the scene's boxes with their ids
/// (at least one). Returns the grid, its report and the network's view of the scene.
pub(crate) fn choose(
    workspace: Aabb,
    resolution: Resolution,
    meta: &ModelMetadata,
    objects: &[(u32, Aabb)],
) -> Result<(Grid, GridReport, FrameView), PipelineError> {
    let scale = frame_scale(workspace, objects, meta)?;
    let (caller, caller_objects) = (workspace, objects);
    // The checks below run in the network's view: the scene times `scale` (itself at 1).
    let workspace = scale_box(workspace, scale);
    let scaled: Vec<(u32, Aabb)>;
    let objects = if scale == 1.0 {
        objects
    } else {
        scaled = objects.iter().map(|&(id, b)| (id, scale_box(b, scale))).collect();
        &scaled
    };
    let (lo, hi) = meta.scene_range();
    let size = [hi[0] - lo[0], hi[1] - lo[1]];
    let limit = [MAX_WORKSPACE_RANGES * size[0], MAX_WORKSPACE_RANGES * size[1]];
    let ws = workspace.size();
    if !(ws.x <= limit[0] * (1.0 + SLACK) && ws.y <= limit[1] * (1.0 + SLACK)) {
        return Err(PipelineError::WorkspaceOutOfRange { workspace: caller, range: size });
    }
    let shift = frame_shift(workspace, objects, meta)?;
    // The box the workspace must lie in, in the caller's frame: on an axis the range covers, the
    // range centred on the workspace (so lingo-core checks it as before); on a wider axis, the
    // workspace itself (its size was checked above, its objects by `frame_shift`).
    let (w0, w1) = (workspace.min(), workspace.max());
    let wide = wider(workspace, size);
    let (x0, x1) = if wide[0] { (w0.x, w1.x) } else { (lo[0] - shift.x, hi[0] - shift.x) };
    let (y0, y1) = if wide[1] { (w0.y, w1.y) } else { (lo[1] - shift.y, hi[1] - shift.y) };
    let range = Aabb::new(Point::new(x0, y0), Point::new(x1, y1))
        .map_err(|e| PipelineError::Geometry(format!("the model's lingo.frame.range: {e}")))?;
    // Back in the caller's frame: the range box, and the default cells as on the table.
    let range = scale_box(range, 1.0 / scale);
    let resolution = match resolution {
        Resolution::CellSize(c) if scale != 1.0 && c == DEFAULT_CELL_SIZE => {
            Resolution::CellSize(c / scale)
        }
        r => r,
    };
    let (workspace, objects) = (caller, caller_objects);
    let chosen = choose_grid(workspace, resolution, range, objects.iter().copied()).map_err(
        |e| match e {
            ResolutionError::OutOfRange => {
                PipelineError::WorkspaceOutOfRange { workspace, range: size }
            }
            ResolutionError::BadCellSize => match resolution {
                Resolution::CellSize(c) => PipelineError::BadCellSize(c),
                Resolution::Cells(..) => PipelineError::Geometry(e.to_string()),
            },
            ResolutionError::CellsTooCoarse(report) => {
                PipelineError::CellsTooCoarse { workspace, report }
            }
            ResolutionError::NoObjects => PipelineError::NoObjects,
            ResolutionError::BadCells => match resolution {
                Resolution::Cells(x, y) => {
                    PipelineError::Geometry(format!("the grid {x}x{y}: {e}"))
                }
                Resolution::CellSize(_) => PipelineError::Geometry(e.to_string()),
            },
            other => PipelineError::Geometry(format!(
                "the grid over the workspace {}: {other}",
                show_box(&workspace)
            )),
        },
    )?;
    Ok((chosen.0, chosen.1, FrameView { scale, shift }))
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
        let (_, r, view) = choose(table, Resolution::default(), &meta(), &objects).unwrap();
        let shift = view.shift;
        assert_eq!(view.scale, 1.0);
        assert!(warning(&r).is_none());
        // The default table is where the range is centred: no shift, to the bit.
        assert_eq!((shift.x.to_bits(), shift.y.to_bits()), (0, 0));
        // Any origin: a table 1.5 m x 0.6 m with its corner at (10, -4) m is centred.
        let far = ws(10.0, -4.0, 11.5, -3.4);
        let (_, _, view) = choose(far, Resolution::default(), &meta(), &[(1, far)]).unwrap();
        let shift = view.shift;
        assert!((shift.x + 10.25).abs() < 1e-5 && (shift.y - 3.95).abs() < 1e-5, "{shift:?}");
        let (_, r, _) = choose(table, Resolution::Cells(64, 32), &meta(), &objects).unwrap();
        let w = warning(&r).unwrap();
        assert!(w.contains("#7") && w.contains("0.0156 x 0.0156 m"), "{w}");
        let e = choose(table, Resolution::Cells(16, 8), &meta(), &objects).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("0.0625 x 0.0625 m (16 x 8)") && m.contains("#7") && m.contains("0.0400 m"),
            "{m}"
        );
        let e =
            choose(ws(-1e6, -1e6, 1e6, 1e6), Resolution::default(), &meta(), &objects).unwrap_err();
        assert!(matches!(e, PipelineError::WorkspaceScale { .. }), "{e:?}");
        let m = e.to_string();
        assert!(m.contains("[-1000000, -1000000] .. [1000000, 1000000] m"), "{m}");
        assert!(m.contains("2000000 x 2000000 m") && m.contains("0.1 m to 200 m across"), "{m}");
        // 2 m x 1 m anywhere is centred on the workspace.
        let two = ws(5.0, 5.0, 7.0, 6.0);
        let (_, _, view) =
            choose(two, Resolution::default(), &meta(), &[(1, ws(5.5, 5.5, 5.6, 5.6))]).unwrap();
        let shift = view.shift;
        assert!((shift.x + 5.5).abs() < 1e-5 && (shift.y + 5.25).abs() < 1e-5, "{shift:?}");
        // Wider than the range on x only: x centres the objects' extent, y the workspace.
        let wide = ws(5.0, 5.0, 8.0, 5.5);
        let pair = [(1, ws(7.0, 5.1, 7.2, 5.2)), (2, ws(7.6, 5.3, 7.8, 5.4))];
        let (g, _, view) = choose(wide, Resolution::default(), &meta(), &pair).unwrap();
        let shift = view.shift;
        assert!(
            (shift.x - (0.5 - 7.4)).abs() < 1e-5 && (shift.y - (0.25 - 5.25)).abs() < 1e-5,
            "{shift:?}"
        );
        // The grid still covers the whole workspace.
        assert!((g.dx() * g.nx() as f32 - 3.0).abs() < 1e-4, "{} x {}", g.dx(), g.nx());
        // Objects spread wider than the range there: the scene is scaled onto the table (3 m
        // x 0.5 m is 3 tables), with the cells the table would have.
        let apart = [(1, ws(5.1, 5.1, 5.2, 5.2)), (2, ws(7.6, 5.3, 7.8, 5.4))];
        let (g, _, view) = choose(wide, Resolution::default(), &meta(), &apart).unwrap();
        assert!((view.scale - 1.0 / 3.0).abs() < 1e-6, "{view:?}");
        assert_eq!((g.nx(), g.ny()), (640, 107), "{} x {}", g.nx(), g.ny());
        // The same objects on a workspace the range covers are simply centred.
        assert!(
            choose(ws(5.0, 5.0, 7.0, 5.5), Resolution::default(), &meta(), &apart[..1]).is_ok()
        );
        // Up to 4 times the range (8 m x 4 m) the objects' extent is centred, unscaled;
        // beyond, scaled; an explicit cell count is kept.
        let (_, _, view) =
            choose(ws(0.0, 0.0, 8.0, 4.0), Resolution::default(), &meta(), &pair).unwrap();
        assert_eq!(view.scale, 1.0);
        let (g, _, view) =
            choose(ws(0.0, 0.0, 20.0, 10.0), Resolution::Cells(1280, 640), &meta(), &pair).unwrap();
        assert_eq!((view.scale, g.nx(), g.ny()), (1.0 / 20.0, 1280, 640));
        // A shelf 0.2 m x 0.1 m is scaled up 5 times; 0.01 m x 0.005 m is refused.
        let small = [(1, ws(0.02, 0.02, 0.03, 0.03))];
        let (g, _, view) =
            choose(ws(0.0, 0.0, 0.2, 0.1), Resolution::default(), &meta(), &small).unwrap();
        assert!((view.scale - 5.0).abs() < 1e-5 && g.nx() == 640, "{view:?} {}", g.nx());
        let e = choose(ws(0.0, 0.0, 0.01, 0.005), Resolution::default(), &meta(), &small);
        assert!(matches!(e, Err(PipelineError::WorkspaceScale { .. })), "{e:?}");
        let e = choose(table, Resolution::CellSize(-1.0), &meta(), &objects).unwrap_err();
        assert!(matches!(e, PipelineError::BadCellSize(_)) && e.to_string().contains("-1"));
        let e = choose(table, Resolution::Cells(0, 3), &meta(), &objects).unwrap_err();
        assert!(e.to_string().contains("the grid 0x3"), "{e}");
    }
}
