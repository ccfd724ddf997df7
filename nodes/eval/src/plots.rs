//! The report's pictures, drawn with plotters into an RGB buffer and written as PNG with `image`:
//! angular-error box plots per scene and lamp (the paper's Fig. 8), error over time, the estimated
//! and true environment light as equirectangular pictures with both dominant directions, and the
//! tracked trajectory against the true one from above.
//!
//! Text needs a font file: plotters' `ab_glyph` renderer reads a TTF (DejaVu Sans from Debian's
//! fonts-dejavu-core by default, `ARLIGHT_FONT` overrides), so no fontconfig/freetype is linked.
use crate::metrics::{self, MAX_STAMP_DIFFERENCE};
use crate::records::{LightRecord, SequenceResult};
use arlight_core::sh;
use glam::Vec3;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Where the font is looked for when `ARLIGHT_FONT` is not set.
pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
const FAMILY: &str = "sans-serif";

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("cannot read the plot font {path}: {reason}; install Debian's fonts-dejavu-core (tools/setup.sh does) or point ARLIGHT_FONT at a TTF file")]
    Font { path: PathBuf, reason: String },
    #[error("drawing {path}: {reason}")]
    Draw { path: PathBuf, reason: String },
    #[error("writing {path}: {source}")]
    Write {
        path: PathBuf,
        source: image::ImageError,
    },
}

/// Registers the TTF font with plotters once per process (plotters keeps `'static` font bytes).
pub fn load_font() -> Result<(), PlotError> {
    static LOADED: OnceLock<Result<(), (PathBuf, String)>> = OnceLock::new();
    let result = LOADED.get_or_init(|| {
        let path = std::env::var_os("ARLIGHT_FONT")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(DEFAULT_FONT));
        let bytes = std::fs::read(&path).map_err(|e| (path.clone(), e.to_string()))?;
        let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
        plotters::style::register_font(FAMILY, FontStyle::Normal, bytes)
            .map_err(|_| (path.clone(), "not a TrueType font".to_string()))
    });
    result
        .clone()
        .map_err(|(path, reason)| PlotError::Font { path, reason })
}

/// Draws `width × height` pixels with `draw` and writes them to `path` as PNG.
fn render(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    load_font()?;
    let mut buffer = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        let err = |reason: String| PlotError::Draw {
            path: path.to_owned(),
            reason,
        };
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        draw(&root).map_err(err)?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    image::save_buffer(path, &buffer, width, height, image::ColorType::Rgb8).map_err(|source| {
        PlotError::Write {
            path: path.to_owned(),
            source,
        }
    })
}

fn s<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// One box of a box plot: its label and the values it summarises.
pub struct BoxGroup {
    pub label: String,
    pub values: Vec<f64>,
}

/// Box plots (quartiles, whiskers at 1.5 IQR as plotters draws them) of angular error, one box per
/// group, like one panel of Fig. 8.
pub fn boxplot(path: &Path, title: &str, groups: &[BoxGroup]) -> Result<(), PlotError> {
    let groups: Vec<&BoxGroup> = groups.iter().filter(|g| !g.values.is_empty()).collect();
    let top = groups
        .iter()
        .flat_map(|g| g.values.iter().copied())
        .fold(10.0f64, f64::max)
        * 1.1;
    let width = (160 + 110 * groups.len() as u32).max(480);
    render(path, (width, 420), |root| {
        // plotters' integer range is inclusive: 0..n-1 holds n segments.
        let last = groups.len().max(1) as u32 - 1;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FAMILY, 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d((0u32..last).into_segmented(), 0f32..top as f32)
            .map_err(s)?;
        let label = |v: &SegmentValue<u32>| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => groups
                .get(*i as usize)
                .map(|g| g.label.clone())
                .unwrap_or_default(),
            SegmentValue::Last => String::new(),
        };
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(groups.len().max(1))
            .x_label_formatter(&label)
            .y_desc("angular error (°)")
            .label_style((FAMILY, 14))
            .draw()
            .map_err(s)?;
        chart
            .draw_series(groups.iter().enumerate().map(|(i, g)| {
                Boxplot::new_vertical(SegmentValue::CenterOf(i as u32), &Quartiles::new(&g.values))
                    .width(40)
                    .style(BLUE.stroke_width(2))
            }))
            .map_err(s)?;
        Ok(())
    })
}

/// Angular error over time (seconds from the first frame) of one sequence, with the lamp switch
/// marked when there is one.
pub fn error_over_time(path: &Path, seq: &SequenceResult) -> Result<(), PlotError> {
    let t0 = seq.frames.first().map(|f| f.stamp).unwrap_or_default();
    let points: Vec<(f64, f64)> = seq
        .frames
        .iter()
        .filter_map(|f| Some((f.stamp.seconds_since(t0), f.angle_error_deg?)))
        .collect();
    let t_end = seq
        .frames
        .last()
        .map(|f| f.stamp.seconds_since(t0))
        .unwrap_or(0.0)
        .max(0.1);
    let top = points.iter().map(|p| p.1).fold(10.0, f64::max) * 1.1;
    render(path, (720, 360), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{}: light direction error", seq.name), (FAMILY, 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..t_end, 0.0..top)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("angular error (°)")
            .label_style((FAMILY, 14))
            .draw()
            .map_err(s)?;
        if let Some(sw) = seq.summary.switch_stamp {
            let x = sw.seconds_since(t0);
            chart
                .draw_series(LineSeries::new([(x, 0.0), (x, top)], RED.stroke_width(1)))
                .map_err(s)?
                .label("lamp switch")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED));
        }
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                BLUE.stroke_width(2),
            ))
            .map_err(s)?
            .label("estimate vs truth")
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLUE));
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))
            .map_err(s)?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FAMILY, 14))
            .draw()
            .map_err(s)?;
        Ok(())
    })
}

/// (azimuth, elevation) in degrees of a world direction, matching `sh::equirect_direction`'s
/// layout (u from azimuth −180° at the left, v from the zenith at the top).
fn az_el(d: Vec3) -> (f64, f64) {
    let d = d.normalize_or_zero();
    (
        (d.y as f64).atan2(d.x as f64).to_degrees(),
        90.0 - (d.z.clamp(-1.0, 1.0) as f64).acos().to_degrees(),
    )
}

/// One panel: the SH light as an equirectangular picture on azimuth/elevation axes with the
/// estimated (red) and true (green) dominant directions.
fn environment_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    light: &LightRecord,
    estimate: Vec3,
    truth: Option<Vec3>,
) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(44)
        .build_cartesian_2d(-180.0..180.0f64, -90.0..90.0f64)
        .map_err(s)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("azimuth (°)")
        .y_desc("elevation (°)")
        .label_style((FAMILY, 12))
        .draw()
        .map_err(s)?;
    let (w, h) = chart.plotting_area().dim_in_pixel();
    let picture = sh::equirect_picture(&light.sh(), w, h);
    let rgb: Vec<u8> = picture.as_slice().iter().flatten().copied().collect();
    let element = BitMapElement::<_>::with_owned_buffer((-180.0, 90.0), (w, h), rgb)
        .ok_or("environment picture has the wrong size")?;
    chart.draw_series(std::iter::once(element)).map_err(s)?;
    let mut marks = vec![(estimate, RED, "estimated")];
    if let Some(t) = truth {
        marks.push((t, GREEN, "true"));
    }
    for (d, color, name) in marks {
        chart
            .draw_series(std::iter::once(Circle::new(
                az_el(d),
                7,
                color.stroke_width(3),
            )))
            .map_err(s)?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 6, y), 5, color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .label_font((FAMILY, 12))
        .draw()
        .map_err(s)?;
    Ok(())
}

/// The estimated and the true environment light of one frame side by side.
pub fn environment(
    path: &Path,
    title: &str,
    estimate: &LightRecord,
    truth: Option<&LightRecord>,
) -> Result<(), PlotError> {
    let est_dir = Vec3::from(estimate.direction_world);
    let true_dir = truth.map(|t| Vec3::from(t.direction_world));
    let width = if truth.is_some() { 1040 } else { 540 };
    render(path, (width, 320), |root| {
        let panels = root.split_evenly((1, if truth.is_some() { 2 } else { 1 }));
        environment_panel(
            &panels[0],
            &format!("{title}: estimated"),
            estimate,
            est_dir,
            true_dir,
        )?;
        if let Some(t) = truth {
            environment_panel(&panels[1], &format!("{title}: true"), t, est_dir, true_dir)?;
        }
        Ok(())
    })
}

/// The tracked trajectory (aligned onto the truth as for the ATE when there is one) and the true
/// one, seen from above (world x, y).
pub fn trajectory_top_view(path: &Path, seq: &SequenceResult) -> Result<(), PlotError> {
    let est = seq.trajectory();
    let truth = seq.true_trajectory();
    let alignment = metrics::ate(&est, &truth, MAX_STAMP_DIFFERENCE)
        .map(|a| a.alignment)
        .unwrap_or_default();
    let xy = |p: glam::DVec3| (p.x, p.y);
    let est_xy: Vec<(f64, f64)> = est
        .iter()
        .map(|p| xy(alignment.transform_point(p.t_world_camera.translation)))
        .collect();
    let true_xy: Vec<(f64, f64)> = truth
        .iter()
        .map(|p| xy(p.t_world_camera.translation))
        .collect();
    let all = est_xy.iter().chain(&true_xy);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    // Equal scales on both axes, with a margin, at least 10 cm wide.
    let half = ((x1 - x0).max(y1 - y0).max(0.1)) * 0.6;
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    render(path, (560, 560), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(format!("{}: trajectory, top view", seq.name), (FAMILY, 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc("world x (m)")
            .y_desc("world y (m)")
            .label_style((FAMILY, 13))
            .draw()
            .map_err(s)?;
        if !true_xy.is_empty() {
            chart
                .draw_series(LineSeries::new(
                    true_xy.iter().copied(),
                    GREEN.stroke_width(3),
                ))
                .map_err(s)?
                .label("true")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], GREEN));
        }
        chart
            .draw_series(LineSeries::new(est_xy.iter().copied(), RED.stroke_width(1)))
            .map_err(s)?
            .label(if truth.is_empty() {
                "estimated"
            } else {
                "estimated (aligned)"
            })
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FAMILY, 13))
            .draw()
            .map_err(s)?;
        Ok(())
    })
}
