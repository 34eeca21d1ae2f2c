//! The PNG plots of `lingo bench`: the score per number of relations (the paper's Fig. 5) and
//! the robustness suite's score against each variant's level.

use std::path::Path;
use std::sync::Once;

use anyhow::anyhow;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use super::eval::TaskResult;
use lingo_suite::robust::{LevelResult, Variant};

/// An ASCII subset of DejaVu Sans (Bitstream Vera licence, see host-tools/assets/README.md),
/// committed so the plot needs no system fonts.
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans-ascii.ttf");

/// Dark, distinct line colours that read on white.
const PALETTE: [RGBColor; 5] = [
    RGBColor(200, 40, 40),
    RGBColor(30, 90, 200),
    RGBColor(20, 140, 60),
    RGBColor(0, 0, 0),
    RGBColor(150, 60, 170),
];

/// A chart of these plots: f64 axes on a PNG.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
/// What drawing on it can fail with.
type DrawError<'b> = DrawingAreaErrorKind<<BitMapBackend<'b> as DrawingBackend>::ErrorType>;

/// One labelled line with a dot at each point.
fn line<'b>(
    chart: &mut Chart<'b, 'b>,
    pts: Vec<(f64, f64)>,
    color: RGBAColor,
    label: String,
    dot: i32,
) -> Result<(), DrawError<'b>> {
    chart
        .draw_series(LineSeries::new(pts.clone(), color.stroke_width(3)))?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
    chart.draw_series(pts.into_iter().map(|p| Circle::new(p, dot, color.filled())))?;
    Ok(())
}

/// The legend, lower left on a pale box.
fn legend<'b>(chart: &mut Chart<'b, 'b>, font: u32) -> Result<(), DrawError<'b>> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", font))
        .draw()
}

fn register() -> anyhow::Result<()> {
    static ONCE: Once = Once::new();
    let mut ok = true;
    ONCE.call_once(|| ok = register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(anyhow!("the committed plot font is invalid")) }
}

/// Draws one line per task with per-relation scores; the x axis is the number of relations.
pub fn plot_depths(path: &Path, grounder: &str, results: &[TaskResult]) -> anyhow::Result<()> {
    register()?;
    let series: Vec<&TaskResult> = results.iter().filter(|r| !r.by_relations.is_empty()).collect();
    if series.is_empty() {
        return Err(anyhow!("no task with several relations was evaluated, nothing to plot"));
    }
    let max_x = series
        .iter()
        .flat_map(|r| r.by_relations.iter().map(|d| d.relations))
        .max()
        .unwrap_or(1)
        .max(2);
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("plot {}: {e}", path.display());
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("Success score by number of relations ({grounder})"), ("sans-serif", 24))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(52)
        .build_cartesian_2d(0.5f64..max_x as f64 + 0.5, 0.0f64..105.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("number of relations")
        .y_desc("success score")
        .x_labels(max_x)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    for (k, r) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()].to_rgba();
        let pts: Vec<(f64, f64)> =
            r.by_relations.iter().map(|d| (d.relations as f64, d.score)).collect();
        line(&mut chart, pts, color, r.task.clone(), 5).map_err(err)?;
    }
    legend(&mut chart, 16).map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Draws the robustness suite: one panel per variant (score against level), a line per
/// grounder, in the order of `results`.
pub fn plot_robustness(path: &Path, results: &[LevelResult]) -> anyhow::Result<()> {
    register()?;
    let variants: Vec<Variant> =
        Variant::ALL.into_iter().filter(|v| results.iter().any(|r| r.variant == *v)).collect();
    let mut grounders: Vec<&str> = Vec::new();
    for r in results {
        if !grounders.contains(&r.grounder.as_str()) {
            grounders.push(&r.grounder);
        }
    }
    if variants.is_empty() {
        return Err(anyhow!("no variant was evaluated, nothing to plot"));
    }
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("plot {}: {e}", path.display());
    let cols = variants.len().min(4);
    let rows = variants.len().div_ceil(cols);
    let root =
        BitMapBackend::new(path, (400 * cols as u32, 330 * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (title, body) = root.split_vertically(40);
    title
        .titled(
            &format!("Robustness suite: score against the true scene ({})", grounders.join(", ")),
            ("sans-serif", 24),
        )
        .map_err(err)?;
    for (panel, v) in body.split_evenly((rows, cols)).iter().zip(&variants) {
        let levels = v.levels();
        let (lo, hi) = levels.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), l| {
            (a.min(f64::from(*l)), b.max(f64::from(*l)))
        });
        let pad = ((hi - lo) * 0.05).max(1e-3);
        let mut chart = ChartBuilder::on(panel)
            .caption(v.name(), ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(40)
            .build_cartesian_2d(lo - pad..hi + pad, 0.0f64..105.0)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(v.unit())
            .y_desc("score")
            .x_labels(6)
            .y_labels(6)
            .y_label_formatter(&|y| format!("{y:.0}"))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        for (k, g) in grounders.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()].to_rgba();
            let pts: Vec<(f64, f64)> = results
                .iter()
                .filter(|r| r.variant == *v && r.grounder == *g)
                .map(|r| (f64::from(r.level), r.score))
                .collect();
            line(&mut chart, pts, color, g.to_string(), 4).map_err(err)?;
        }
        legend(&mut chart, 13).map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// The reliability diagram of the success probability: per bin of predicted probability, the
/// share of episodes that succeeded, for the fresh episodes (and the fitting ones when given),
/// against the diagonal of perfect calibration; points sized by how many episodes a bin holds.
pub fn plot_reliability(
    path: &Path,
    fit: Option<&[lingo_runtime::pipeline::confidence::Bin]>,
    check: &[lingo_runtime::pipeline::confidence::Bin],
    ece: f64,
) -> anyhow::Result<()> {
    register()?;
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("plot {}: {e}", path.display());
    let root = BitMapBackend::new(path, (640, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Success probability: reliability (fresh episodes, ECE {ece:.3})"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0f64..1.0, 0.0f64..1.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("predicted probability of success")
        .y_desc("share of goals that succeeded")
        .x_labels(11)
        .y_labels(11)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(err)?;
    let grey = RGBColor(150, 150, 150).to_rgba();
    chart
        .draw_series(LineSeries::new(vec![(0.0, 0.0), (1.0, 1.0)], grey.stroke_width(2)))
        .map_err(err)?
        .label("perfect calibration")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2)));
    let total: usize = check.iter().map(|b| b.count).sum::<usize>().max(1);
    let sets = [("fresh episodes", Some(check), PALETTE[1]), ("fitting episodes", fit, PALETTE[0])];
    for (name, bins, color) in sets {
        let Some(bins) = bins else { continue };
        let color = color.to_rgba();
        let pts: Vec<(f64, f64, usize)> = bins
            .iter()
            .filter(|b| b.count > 0)
            .map(|b| (b.confidence, b.accuracy, b.count))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), color.stroke_width(2)))
            .map_err(err)?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        chart
            .draw_series(pts.iter().map(|&(x, y, n)| {
                let r = 3 + (12.0 * (n as f64 / total as f64).sqrt()) as i32;
                Circle::new((x, y), r, color.filled())
            }))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::dataset::generate_split;
    use crate::bench::eval::evaluate;
    use crate::bench::grounder::Oracle;
    use crate::bench::task::{Split, Task};
    use indicatif::ProgressBar;

    #[test]
    fn writes_a_png_and_refuses_an_empty_plot() {
        let eps = generate_split(Task::Composite, Split::Test, 12, None).unwrap();
        let r = evaluate(Task::Composite, &eps, &Oracle, &ProgressBar::hidden());
        let path = std::env::temp_dir().join(format!("lingo-plot-{}.png", std::process::id()));
        plot_depths(&path, "oracle", &[r]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let eps = generate_split(Task::ParagonSimple, Split::Test, 2, None).unwrap();
        let r = evaluate(Task::ParagonSimple, &eps, &Oracle, &ProgressBar::hidden());
        assert!(plot_depths(&path, "oracle", &[r]).is_err());
    }

    #[test]
    fn writes_the_robustness_panels_and_refuses_an_empty_plot() {
        use lingo_suite::robust::{Variant, evaluate, perturb};
        let eps = generate_split(Task::Composite, Split::Test, 4, None).unwrap();
        let mut results = Vec::new();
        for v in [Variant::Jitter, Variant::Edge] {
            for &l in v.levels() {
                let pairs: Vec<_> = eps.iter().map(|e| perturb(e, v, l).unwrap()).collect();
                results.push(evaluate(v, l, &pairs, &Oracle, &ProgressBar::hidden()));
            }
        }
        let path =
            std::env::temp_dir().join(format!("lingo-robust-plot-{}.png", std::process::id()));
        plot_robustness(&path, &results).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert!(plot_robustness(&path, &[]).is_err());
    }
}
