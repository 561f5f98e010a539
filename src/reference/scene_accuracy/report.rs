//! The accuracy report as Markdown and as an SVG plot of error against time.

use super::{AccuracyReport, Region};

pub fn to_markdown(r: &AccuracyReport) -> String {
    let mut out = format!(
        "# Accuracy against time: {}\n\n{}×{} pixels, {} on translucent objects. Reference: \
         random walk, {} spp in {:.1} s (its own relative noise {:.2}%). Errors are relative \
         RMSE over the object's pixels; bias and noise from two independent renders per \
         budget. Diffusion profiles normalized: {}. Time is to one image: the set-up (building the \
         scene for the method: BVH, reach tables, textures) plus the render.\n\n| method | spp | time (s) | set-up (s) | render (s) | error | bias | noise |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
        r.scene,
        r.width,
        r.height,
        r.object_pixels,
        r.reference_spp,
        r.reference_seconds,
        100.0 * r.reference_noise,
        r.normalization
            .as_deref()
            .unwrap_or("as each material says (by default, on its object)")
    );
    for c in &r.curves {
        for p in &c.points {
            out += &format!(
                "| {} | {} | {:.3} | {:.3} | {:.3} | {:.2}% | {:.2}% | {:.2}% |\n",
                c.method,
                p.spp,
                p.seconds,
                c.setup_seconds,
                p.render_seconds,
                100.0 * p.error,
                100.0 * p.bias,
                100.0 * p.noise
            );
        }
    }
    let texture: Vec<String> = r
        .curves
        .iter()
        .filter_map(|c| {
            c.texture_setup.map(|t| {
                format!(
                    "- {}: atlas {:.3} s, irradiance {:.3} s, blur {:.3} s, depth map {:.3} s\n",
                    c.method, t.atlas, t.irradiance, t.blur, t.depth_map
                )
            })
        })
        .collect();
    if !texture.is_empty() {
        out += "\n## Texture-space set-up\n\nThe textures are made once per scene: their noise is the same in both renders of a budget, so it counts as bias.\n\n";
        out += &texture.concat();
    }
    out += "\n## Bias floors\n\n";
    for c in &r.curves {
        out += &match c.stops_improving_at_spp {
            Some(spp) => format!(
                "- {}: {:.2}%, reached by {} spp\n",
                c.method,
                100.0 * c.bias_floor,
                spp
            ),
            None => format!(
                "- {}: {:.2}% (still improving at the largest budget)\n",
                c.method,
                100.0 * c.bias_floor
            ),
        };
    }
    out += &where_biased(r);
    if !r.crossovers.is_empty() {
        out += "\n## Where the random walk becomes cheaper\n\n";
        for x in &r.crossovers {
            out += &match (x.error_below, x.walk_seconds) {
                (Some(e), Some(t)) => format!(
                    "- than {}: below {:.2}% error (the walk needs {:.2} s per render there{})\n",
                    x.model,
                    100.0 * e,
                    t,
                    if x.extrapolated {
                        ", extrapolated beyond its largest budget"
                    } else {
                        ""
                    }
                ),
                _ => format!(
                    "- than {}: not down to a tenth of the smallest error measured\n",
                    x.model
                ),
            };
        }
    }
    if !r.skipped.is_empty() {
        out += "\n## Not applicable here\n\n";
        for (m, why) in &r.skipped {
            out += &format!("- {m}: {why}\n");
        }
    }
    out
}

/// Error against time on log-log axes, one line per method.
pub fn to_svg(r: &AccuracyReport) -> std::result::Result<String, String> {
    use plotters::prelude::*;
    let pts: Vec<(f64, f64)> = r
        .curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| (p.seconds, p.error)))
        .filter(|(t, e)| *t > 0.0 && *e > 0.0)
        .collect();
    let (t0, t1, e0, e1) = pts.iter().fold(
        (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64),
        |(t0, t1, e0, e1), &(t, e)| (t0.min(t), t1.max(t), e0.min(e), e1.max(e)),
    );
    if pts.is_empty() {
        return Err("no measured points to plot".into());
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("error against time: {}", r.scene),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (t0 / 1.5..t1 * 1.5).log_scale(),
                (e0 / 1.5..e1 * 1.5).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("wall time per render (s)")
            .y_desc("relative RMSE")
            .x_label_formatter(&|x| format!("{x:.2}"))
            .y_label_formatter(&|y| format!("{:.1}%", 100.0 * y))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, c) in r.curves.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            let style = ShapeStyle {
                color: colour,
                filled: false,
                stroke_width: if c.method == "random-walk" { 3 } else { 2 },
            };
            let line: Vec<(f64, f64)> = c
                .points
                .iter()
                .filter(|p| p.seconds > 0.0 && p.error > 0.0)
                .map(|p| (p.seconds, p.error))
                .collect();
            chart
                .draw_series(LineSeries::new(line.clone(), style))
                .map_err(|e| e.to_string())?
                .label(c.method.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            chart
                .draw_series(line.into_iter().map(|p| Circle::new(p, 3, style.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The bias table at each method's largest budget: per channel over the object, over 8×8
/// blocks, and per region of the lighting.
fn where_biased(r: &AccuracyReport) -> String {
    let pct = |v: [f64; 3]| {
        format!(
            "{:+.1} / {:+.1} / {:+.1}",
            100.0 * v[0],
            100.0 * v[1],
            100.0 * v[2]
        )
    };
    let regions: Vec<(Region, usize)> = r
        .region_pixels
        .iter()
        .copied()
        .filter(|&(_, n)| n > 0)
        .collect();
    let mut out = format!(
        "\n## Where the bias is (largest budget, against the walk)\n\nPer channel R / G / B in %: the \
         object's mean, its standard error, the bias-only relative RMSE over {b}×{b} blocks, and the \
         mean per region of the dominant light's direct irradiance (lit ≥ 25% of the object's \
         brightest, far side ≤ 1%). Object pixels per region: {}. Difference images: \
         `difference-<method>.png` (red brighter than the walk, blue darker, ±25% full scale).\n\n\
         | method | spp | object mean | ± | 8×8 block bias |",
        regions
            .iter()
            .map(|(g, n)| format!("{} {n}", g.name()))
            .collect::<Vec<_>>()
            .join(", "),
        b = super::regions::BLOCK
    );
    for (g, _) in &regions {
        out += &format!(" {} |", g.name());
    }
    out += "\n|---|---:|---|---|---:|";
    out += &"---|".repeat(regions.len());
    out += "\n";
    for c in &r.curves {
        let Some(d) = &c.detail else { continue };
        out += &format!(
            "| {} | {} | {} | {} | {:.1}% |",
            c.method,
            d.spp,
            pct(d.mean_bias),
            pct(d.mean_bias_stderr).replace('+', ""),
            100.0 * d.block_bias
        );
        for (g, _) in &regions {
            match d.regions.iter().find(|x| x.region == *g) {
                Some(x) => out += &format!(" {} |", pct(x.bias)),
                None => out += " – |",
            }
        }
        out += "\n";
    }
    out
}
