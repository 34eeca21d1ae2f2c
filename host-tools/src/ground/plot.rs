//! `lingo ground --plot PNG`: the final log-density over the workspace as a heatmap, with the
//! objects drawn as labelled boxes, the cells the placement mask forbids shaded, the goal and
//! the ranked candidates marked; below it one small panel per relation step.
//!
//! Layout (pixels; docs/guides/ground.md): width 960; a 34-pixel title; the main panel 920 wide and
//! as tall as the workspace's aspect gives (460 for the default 1.0 m x 0.5 m table, clamped to
//! 120 ..= 920); a 22-pixel legend; then rows of up to four step panels, each 221 wide and as
//! tall as the aspect gives (111 by default, clamped to 40 ..= 221) plus an 18-pixel title and
//! 12 pixels of gap; 20 pixels of bottom margin. The default table with M relations gives
//! 960 x (536 + 141 * ceil(M / 4)).

use std::path::Path;
use std::sync::Once;

use anyhow::anyhow;
use lingo_core::{Aabb, Mixture, Point};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::Grounded;
use crate::scene_file::SceneFile;

/// The ASCII subset of DejaVu Sans committed in host-tools/assets (the bench plot's font).
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans-ascii.ttf");

const WIDTH: u32 = 960;
const MARGIN: i32 = 20;
const TITLE_H: i32 = 34;
const LEGEND_H: i32 = 22;
const MAIN_W: i32 = WIDTH as i32 - 2 * MARGIN;
const COLS: i32 = 4;
const GAP: i32 = 12;
const PANEL_W: i32 = (MAIN_W - (COLS - 1) * GAP) / COLS;
const PANEL_TITLE_H: i32 = 18;

/// Most log-density range shown, in nats below the maximum; lower values get the darkest colour.
pub const RANGE_NATS: f32 = 12.0;

/// The heatmap is evaluated once per this many pixels in each direction.
const SUBSAMPLE: i32 = 2;

fn register() -> anyhow::Result<()> {
    static ONCE: Once = Once::new();
    let mut ok = true;
    ONCE.call_once(|| ok = register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(anyhow!("the committed plot font is invalid")) }
}

/// Pixel sizes of the parts, from the workspace aspect.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layout {
    main_h: i32,
    panel_h: i32,
    rows: i32,
}

impl Layout {
    fn new(workspace: &Aabb, steps: usize) -> Self {
        let aspect = workspace.size().y / workspace.size().x;
        let main_h = ((MAIN_W as f32 * aspect).round() as i32).clamp(120, MAIN_W);
        let panel_h = ((PANEL_W as f32 * aspect).round() as i32).clamp(40, PANEL_W);
        let rows = (steps as i32 + COLS - 1) / COLS;
        Layout { main_h, panel_h, rows }
    }

    fn height(&self) -> u32 {
        (TITLE_H
            + self.main_h
            + LEGEND_H
            + self.rows * (PANEL_TITLE_H + self.panel_h + GAP)
            + MARGIN) as u32
    }
}

/// The size in pixels of the plot of `steps` relations over `workspace`.
pub fn plot_size(workspace: &Aabb, steps: usize) -> (u32, u32) {
    (WIDTH, Layout::new(workspace, steps).height())
}

/// An approximation of matplotlib's viridis through five stops.
fn viridis(t: f32) -> RGBColor {
    const STOPS: [(f32, f32, f32); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |u: f32, v: f32| (u + (v - u) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A panel: a pixel rectangle showing the workspace.
#[derive(Clone, Copy, Debug)]
struct Panel {
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    ws: Aabb,
}

impl Panel {
    /// The scene point at the centre of pixel (px, py) of the panel.
    fn point(&self, px: i32, py: i32) -> Point {
        let s = self.ws.size();
        Point::new(
            self.ws.min().x + (px as f32 + 0.5) / self.w as f32 * s.x,
            self.ws.max().y - (py as f32 + 0.5) / self.h as f32 * s.y,
        )
    }

    /// The pixel of a scene point (y grows downwards on the image).
    fn pixel(&self, p: Point) -> (i32, i32) {
        let s = self.ws.size();
        (
            self.x0 + ((p.x - self.ws.min().x) / s.x * self.w as f32).round() as i32,
            self.y0 + ((self.ws.max().y - p.y) / s.y * self.h as f32).round() as i32,
        )
    }

    fn rect(&self, b: &Aabb) -> [(i32, i32); 2] {
        let (x0, y1) = self.pixel(b.min());
        let (x1, y0) = self.pixel(b.max());
        [(x0, y0), (x1, y1)]
    }
}

/// Log densities of every step on the subsampled pixel grid of `panel`, row-major.
fn step_values(panel: &Panel, steps: &[Mixture]) -> (i32, i32, Vec<Vec<f32>>) {
    let (gw, gh) = ((panel.w + SUBSAMPLE - 1) / SUBSAMPLE, (panel.h + SUBSAMPLE - 1) / SUBSAMPLE);
    let values = steps
        .iter()
        .map(|m| {
            let mut v = Vec::with_capacity((gw * gh) as usize);
            for gy in 0..gh {
                for gx in 0..gw {
                    let p =
                        panel.point(gx * SUBSAMPLE + SUBSAMPLE / 2, gy * SUBSAMPLE + SUBSAMPLE / 2);
                    v.push(m.log_density(p));
                }
            }
            v
        })
        .collect();
    (gw, gh, values)
}

/// The values mapped to the darkest and the brightest colour: the maximum, and the minimum
/// but at most [`RANGE_NATS`] below the maximum (a flat distribution still shows its shape).
fn colour_range(values: &[f32]) -> (f32, f32) {
    let finite = values.iter().copied().filter(|v| v.is_finite());
    let hi = finite.clone().fold(f32::NEG_INFINITY, f32::max);
    let lo = finite.fold(f32::INFINITY, f32::min);
    if !hi.is_finite() {
        return (0.0, 0.0);
    }
    (lo.max(hi - RANGE_NATS), hi)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Fills `panel` with `values` (a `gw` x `gh` grid over it) normalised to the range shown; the
/// cells `shade` marks are darkened.
fn heatmap(
    root: &Area<'_>,
    panel: &Panel,
    gw: i32,
    values: &[f32],
    shade: Option<&dyn Fn(Point) -> bool>,
) -> anyhow::Result<()> {
    let (lo, hi) = colour_range(values);
    for py in 0..panel.h {
        for px in 0..panel.w {
            let v = values[((py / SUBSAMPLE) * gw + px / SUBSAMPLE) as usize];
            let t = if hi > lo { (v - lo) / (hi - lo) } else { 1.0 };
            let mut c = viridis(t);
            if let Some(f) = shade
                && f(panel.point(px, py))
            {
                c = RGBColor(
                    (c.0 as f32 * 0.35 + 60.0) as u8,
                    (c.1 as f32 * 0.35 + 60.0) as u8,
                    (c.2 as f32 * 0.35 + 60.0) as u8,
                );
            }
            root.draw_pixel((panel.x0 + px, panel.y0 + py), &c).map_err(|e| anyhow!("{e}"))?;
        }
    }
    Ok(())
}

/// Shortens `s` to `n` characters with an ellipsis.
fn clip(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut c: String = s.chars().take(n.saturating_sub(3)).collect();
        c.push_str("...");
        c
    }
}

/// The ASCII the committed font can draw; other characters become '?'.
fn ascii(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii() && !c.is_ascii_control() { c } else { '?' }).collect()
}

/// Writes the plot of `g` over `scene` for `instruction` to `path`.
pub fn write(
    path: &Path,
    scene: &SceneFile,
    instruction: &str,
    g: &Grounded,
) -> anyhow::Result<()> {
    register()?;
    let ws = scene.workspace_box()?;
    let layout = Layout::new(&ws, g.grounding.mixtures.len());
    let (w, h) = (WIDTH, layout.height());
    // Creating the file first gives a plain I/O message for a bad path; plotters' own error
    // for it is a nested debug dump.
    std::fs::File::create(path)
        .map_err(|e| anyhow!("cannot write the plot {}: {e}", path.display()))?;
    let err = |e: DrawError| anyhow!("cannot write the plot {}: {e}", path.display());
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let title = TextStyle::from(("sans-serif", 18).into_font()).color(&BLACK);
    root.draw_text(&ascii(&clip(instruction, 96)), &title, (MARGIN, 8)).map_err(err)?;
    let main = Panel { x0: MARGIN, y0: TITLE_H, w: MAIN_W, h: layout.main_h, ws };
    draw_main(&root, &main, scene, g, &err)?;
    draw_steps(&root, &layout, ws, scene, g, &err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// A failure of the bitmap backend.
type DrawError = DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>;

/// The main panel: the sum of the steps' log densities, the mask shading, the boxes, the goal
/// and the candidates, and the legend below.
fn draw_main(
    root: &Area<'_>,
    main: &Panel,
    scene: &SceneFile,
    g: &Grounded,
    err: &dyn Fn(DrawError) -> anyhow::Error,
) -> anyhow::Result<()> {
    let ws = main.ws;
    let small = TextStyle::from(("sans-serif", 13).into_font()).color(&BLACK);
    let label_style = TextStyle::from(("sans-serif", 13).into_font()).color(&WHITE);
    let (gw, _, per_step) = step_values(main, &g.grounding.mixtures);
    let mut total = vec![0.0f32; per_step.first().map_or(0, Vec::len)];
    for s in &per_step {
        for (t, v) in total.iter_mut().zip(s) {
            *t += v;
        }
    }
    let forbidden = |p: Point| !g.mask.allows(&ws, p);
    heatmap(root, main, gw, &total, Some(&forbidden)).map_err(|e| anyhow!("plot: {e}"))?;
    let source = g.source.as_ref().map(|s| s.id);
    let references: Vec<u32> = g.references.iter().map(|r| r.id).collect();
    for o in &scene.objects {
        let b = o.bbox()?;
        let color = if Some(o.id) == source {
            RGBColor(255, 140, 0)
        } else if references.contains(&o.id) {
            WHITE
        } else {
            RGBColor(190, 190, 190)
        };
        root.draw(&Rectangle::new(main.rect(&b), color.stroke_width(2))).map_err(err)?;
        let [(x0, y0), _] = main.rect(&b);
        let text = ascii(&clip(&format!("{} #{}", o.label, o.id), 28));
        let y = (y0 - 15).max(main.y0 + 1);
        root.draw_text(&text, &label_style, (x0.max(main.x0 + 1), y)).map_err(err)?;
    }
    for (k, r) in g.grounding.alternatives.iter().enumerate().skip(1) {
        let c = main.pixel(r.goal.point);
        root.draw(&Circle::new(c, 8, WHITE.stroke_width(2))).map_err(err)?;
        root.draw_text(&format!("{}", k + 1), &label_style, (c.0 + 9, c.1 - 7)).map_err(err)?;
    }
    let gp = main.pixel(g.grounding.goal.point);
    root.draw(&Cross::new(gp, 9, WHITE.stroke_width(5))).map_err(err)?;
    root.draw(&Cross::new(gp, 8, RGBColor(220, 20, 20).stroke_width(3))).map_err(err)?;
    let (lo, hi) = colour_range(&total);
    let legend = format!(
        "final log density from {lo:.1} (dark) to {hi:.1} (yellow), at most {RANGE_NATS:.0} nats; \
         shaded: the mask forbids; x: goal ({:.3}, {:.3}); circles: next candidates",
        g.grounding.goal.point.x, g.grounding.goal.point.y
    );
    root.draw_text(&ascii(&legend), &small, (MARGIN, main.y0 + main.h + 4)).map_err(err)?;
    Ok(())
}

/// One small panel per relation step, below the legend: the step's log density, the boxes
/// (its reference white) and the step's relation as the title.
fn draw_steps(
    root: &Area<'_>,
    layout: &Layout,
    ws: Aabb,
    scene: &SceneFile,
    g: &Grounded,
    err: &dyn Fn(DrawError) -> anyhow::Error,
) -> anyhow::Result<()> {
    let small = TextStyle::from(("sans-serif", 13).into_font()).color(&BLACK);
    let top = TITLE_H + layout.main_h + LEGEND_H;
    for (i, m) in g.grounding.mixtures.iter().enumerate() {
        let (row, col) = (i as i32 / COLS, i as i32 % COLS);
        let panel = Panel {
            x0: MARGIN + col * (PANEL_W + GAP),
            y0: top + row * (PANEL_TITLE_H + layout.panel_h + GAP) + PANEL_TITLE_H,
            w: PANEL_W,
            h: layout.panel_h,
            ws,
        };
        let (pgw, _, v) = step_values(&panel, std::slice::from_ref(m));
        heatmap(root, &panel, pgw, &v[0], None).map_err(|e| anyhow!("plot: {e}"))?;
        for o in &scene.objects {
            let color = if g.references.get(i).is_some_and(|r| r.id == o.id) {
                WHITE
            } else {
                RGBColor(170, 170, 170)
            };
            root.draw(&Rectangle::new(panel.rect(&o.bbox()?), color.stroke_width(1)))
                .map_err(err)?;
        }
        let name = match g.relations.get(i) {
            Some(r) => format!("step {}: {} \"{}\"", i + 1, r.predicate, r.reference),
            None => format!("step {}", i + 1),
        };
        root.draw_text(&ascii(&clip(&name, 34)), &small, (panel.x0, panel.y0 - PANEL_TITLE_H + 2))
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_table_sizes_follow_the_documented_formula() {
        let ws = lingo_core::default_workspace();
        assert_eq!(plot_size(&ws, 1), (960, 536 + 141));
        assert_eq!(plot_size(&ws, 4), (960, 536 + 141));
        assert_eq!(plot_size(&ws, 5), (960, 536 + 2 * 141));
        assert_eq!(plot_size(&ws, 8), (960, 536 + 2 * 141));
    }

    #[test]
    fn colour_range_is_clipped_below_the_maximum() {
        assert_eq!(colour_range(&[-1.0, -3.0, f32::NEG_INFINITY]), (-3.0, -1.0));
        assert_eq!(colour_range(&[0.0, -100.0]), (-RANGE_NATS, 0.0));
        assert_eq!(colour_range(&[f32::NEG_INFINITY]), (0.0, 0.0));
    }

    #[test]
    fn colours_run_from_purple_to_yellow() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f32::NAN), viridis(0.0));
        assert_eq!(viridis(-3.0), viridis(0.0));
        assert_eq!(viridis(0.5), RGBColor(33, 145, 140));
    }

    #[test]
    fn panel_pixels_and_points_agree() {
        let p = Panel { x0: 20, y0: 34, w: 920, h: 460, ws: lingo_core::default_workspace() };
        assert_eq!(p.pixel(Point::new(0.0, 0.5)), (20, 34));
        assert_eq!(p.pixel(Point::new(1.0, 0.0)), (940, 494));
        let q = p.point(0, 0);
        assert!((q.x - 0.5 / 920.0).abs() < 1e-6 && (q.y - (0.5 - 0.25 / 460.0)).abs() < 1e-6);
        assert_eq!(clip("abcdef", 5), "ab...");
        assert_eq!(ascii("caf\u{e9}"), "caf?");
    }
}
