//! The paper's figures (Figs. 6-12) and E6's and E8's of an experiment, drawn from its tables and statistics as
//! PNG and SVG with plotters. Text uses the DejaVu Sans font compiled into the crate, so no
//! system font is needed, and the same data gives the same bytes.

mod baselines;
mod boxes;
mod comms;
mod margins;
mod queue;
mod single_type;

use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::error::LabError;
use crate::experiments::{Experiment, Statistics};
use crate::table::Table;

/// Every figure's size in pixels (PNG) or user units (SVG).
pub const SIZE: (u32, u32) = (1024, 768);

/// The font family the figures use; registered from the embedded font.
const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");

/// A drawing result of backend `DB`.
pub type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// One figure, drawable on any backend.
pub trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB>;
}

/// Series colours (colour-blind safe, Okabe-Ito).
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(213, 94, 0),
    RGBColor(86, 180, 233),
];

/// The title's style.
pub fn title_font() -> TextStyle<'static> {
    (FONT, 26).into_font().into()
}

/// The axis descriptions' style.
pub fn label_font() -> TextStyle<'static> {
    (FONT, 20).into_font().into()
}

/// The tick labels' and legends' style.
pub fn tick_font() -> TextStyle<'static> {
    (FONT, 16).into_font().into()
}

/// A chart's standard margins and label areas.
pub fn chart<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.caption(title, title_font())
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80);
    b
}

/// The series' legend, in a white box at `at`, as every figure draws it.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    c: &mut ChartContext<'a, DB, CT>,
    at: SeriesLabelPosition,
) -> Drawn<DB> {
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(tick_font())
        .position(at)
        .draw()
}

/// A [lo, hi] range around the finite `values`, padded by 5% (0..1 when there are none).
/// The label of category `x` on an axis of categories at 0, 1, 2, ...: its name at a whole
/// number, nothing between.
pub fn label_of(names: &[String], x: f64) -> String {
    let i = x.round();
    if (x - i).abs() < 1e-6 && i >= 0.0 {
        names.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

pub fn padded(values: impl IntoIterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return 0.0..1.0;
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 1e-12 {
            lo.abs() * 0.1
        } else {
            1.0
        };
        return lo - d..hi + d;
    }
    let pad = 0.05 * (hi - lo);
    lo - pad..hi + pad
}

/// `range` with 25% more room on top, for the legend.
pub fn headroom(range: std::ops::Range<f64>) -> std::ops::Range<f64> {
    range.start..range.end + 0.25 * (range.end - range.start)
}

fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .unwrap_or_else(|_| panic!("the embedded font is a valid TrueType font"));
    });
}

/// `name.png` and `name.svg` of `figure`.
pub fn render(name: &str, figure: &impl Figure) -> Result<Vec<(String, Vec<u8>)>, LabError> {
    register();
    let err = |reason: String| LabError::Figure {
        name: name.to_owned(),
        reason,
    };
    let (w, h) = SIZE;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        figure.draw(&root).map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        figure.draw(&root).map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    let mut png_bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png_bytes, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| err(e.to_string()))?;
        writer
            .write_image_data(&rgb)
            .map_err(|e| err(e.to_string()))?;
    }
    Ok(vec![
        (format!("{name}.png"), png_bytes),
        (format!("{name}.svg"), svg.into_bytes()),
    ])
}

/// The names (without extension) of the figures of `experiment`.
pub fn names(experiment: Experiment) -> &'static [&'static str] {
    match experiment {
        Experiment::Fairness => &["fig6-fairness"],
        Experiment::MarginsGatherer => &["fig7-margins-gatherer"],
        Experiment::MarginsHunter => &["fig8-margins-hunter"],
        Experiment::Queue => &["fig9-queue", "fig10-queue-fairness", "fig11-convergence"],
        Experiment::SingleType => &["fig12-single-type"],
        Experiment::Comms => &[
            "comms-latency",
            "comms-gathered",
            "comms-heatmap",
            "comms-range",
        ],
        Experiment::Baselines => &["baselines-paper", "baselines-obstacles"],
    }
}

/// The figures of `experiment` (PNG then SVG of each, in `names` order) from its tables and
/// statistics.
pub fn draw(
    experiment: Experiment,
    tables: &[Table],
    statistics: &Statistics,
) -> Result<Vec<(String, Vec<u8>)>, LabError> {
    let names = names(experiment);
    let mut out = Vec::new();
    match statistics {
        Statistics::Fairness(s) => out.extend(render(names[0], &boxes::Fairness::new(s))?),
        Statistics::Margins(s) => {
            let role = if experiment == Experiment::MarginsGatherer {
                "gatherers"
            } else {
                "hunters"
            };
            out.extend(render(names[0], &margins::Heatmap::new(s, role))?);
        }
        Statistics::Queue(s) => {
            out.extend(render(names[0], &boxes::QueueEta::new(s))?);
            out.extend(render(names[1], &boxes::QueueFairness::new(&tables[0])?)?);
            out.extend(render(names[2], &queue::Convergence { stats: s })?);
        }
        Statistics::SingleType(s) => {
            out.extend(render(names[0], &single_type::SingleType { stats: s })?)
        }
        Statistics::Comms(s) => {
            use comms::Metric;
            let latency = |metric| comms::Latency { stats: s, metric };
            out.extend(render(names[0], &latency(Metric::EtaT))?);
            out.extend(render(names[1], &latency(Metric::Gathered))?);
            out.extend(render(names[2], &comms::Heatmap { stats: s })?);
            out.extend(render(names[3], &comms::Range { stats: s })?);
        }
        Statistics::Baselines(s) => {
            // One figure per map the run has.
            let maps = crate::experiments::baselines::MAPS.map(|m| m.0);
            for (name, map) in names.iter().zip(maps) {
                if s.cells.iter().any(|c| c.labels.map == map) {
                    out.extend(render(name, &baselines::Bars { stats: s, map })?);
                }
            }
        }
    }
    Ok(out)
}
