//! What `lucent profile` prints: per channel Rd, Td, the mean free path and r_max, a radial
//! table, as text, JSON or CSV, and an SVG plot of R(r)·r on log axes for several models.

use super::limits;
use super::*;
use std::collections::BTreeMap;

/// Per-channel summary of one model.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ChannelReport {
    pub total_reflectance: f64,
    pub total_transmittance: f64,
    pub mean_free_path_mm: f64,
    /// Radius holding 99% of the reflected energy.
    pub r_max_99_mm: f64,
    /// (r mm, R(r) per mm², T(r) per mm²).
    pub radial: Vec<[f64; 3]>,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct ModelReport {
    pub model: String,
    pub channels: Vec<ChannelReport>,
}

/// Radii of the printed table: 0 and 24 log-spaced from 1e-3 mm to 30 mm.
pub fn report_radii() -> Vec<f64> {
    std::iter::once(0.0)
        .chain((0..24).map(|i| 1e-3 * 30_000f64.powf(i as f64 / 23.0)))
        .collect()
}

pub fn report(spec: &ProfileSpec, kind: ModelKind) -> std::result::Result<ModelReport, String> {
    let profile = spec.build(kind)?;
    let top = spec.top();
    let radii = report_radii();
    let channels = profile
        .channels
        .iter()
        .zip(top)
        .map(|(c, coeff)| ChannelReport {
            total_reflectance: c.total_reflectance(),
            total_transmittance: c.total_transmittance(),
            mean_free_path_mm: coeff.mean_free_path_mm(),
            r_max_99_mm: c.r_max(0.99),
            radial: radii
                .iter()
                .map(|&r| [r, c.reflectance(r), c.transmittance(r)])
                .collect(),
        })
        .collect();
    Ok(ModelReport {
        model: format!("{kind:?}"),
        channels,
    })
}

/// Reads a material: a preset name, or `key=value` pairs (values as TOML: numbers or
/// [r, g, b] arrays) with either σa and σs′ (or σs and g), or the artist's pair rd and mfp.
pub fn parse_material(args: &[String], fdr: FdrMethod) -> std::result::Result<ProfileSpec, String> {
    let presets_list = presets::names().join(", ");
    let keys = "sigma_a, sigma_s_prime or sigma_s with g, eta; or rd, mfp, eta, g";
    if args.is_empty() {
        return Err(format!(
            "name a material ({presets_list}) or give parameters ({keys})"
        ));
    }
    if args.len() == 1 && !args[0].contains('=') {
        let name = args[0].as_str();
        if name == "skin-3layer" {
            return Ok(ProfileSpec {
                fdr,
                ..ProfileSpec::skin()
            });
        }
        let table = presets::jensen_2001();
        let m = table.get(name).ok_or_else(|| {
            format!(
                "no material is named `{name}`; accepted: {presets_list}, or parameters ({keys})"
            )
        })?;
        let mut spec = ProfileSpec::homogeneous(m.coefficients());
        spec.fdr = fdr;
        return Ok(spec);
    }
    let mut values: BTreeMap<String, [f64; 3]> = BTreeMap::new();
    for a in args {
        let (k, v) = a
            .split_once('=')
            .ok_or_else(|| format!("`{a}` is not key=value; accepted keys: {keys}"))?;
        let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {v}"))
            .map_err(|_| format!("`{a}`: the value is not a number or [r, g, b]"))?
            .remove("v")
            .unwrap_or(toml::Value::Integer(0));
        let as_f64 = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        let triple = match &parsed {
            toml::Value::Array(xs) if xs.len() == 3 => {
                let v: Option<Vec<f64>> = xs.iter().map(as_f64).collect();
                let v = v.ok_or_else(|| format!("`{a}`: every entry must be a number"))?;
                [v[0], v[1], v[2]]
            }
            x => {
                [as_f64(x)
                    .ok_or_else(|| format!("`{a}`: the value is not a number or [r, g, b]"))?;
                    3]
            }
        };
        // g may be negative (backward scattering), as in the scene format; every other
        // parameter is a non-negative quantity.
        if triple
            .iter()
            .any(|x| !x.is_finite() || (*x < 0.0 && k != "g"))
        {
            return Err(format!("`{a}`: values must be finite and non-negative"));
        }
        let known = [
            "sigma_a",
            "sigma_s_prime",
            "sigma_s",
            "g",
            "eta",
            "rd",
            "mfp",
        ];
        if !known.contains(&k) {
            return Err(format!("unknown parameter `{k}`; accepted keys: {keys}"));
        }
        values.insert(k.to_string(), triple);
    }
    let get = |k: &str| values.get(k).copied();
    let eta = get("eta").unwrap_or([1.3; 3]);
    let g = get("g").unwrap_or([0.0; 3]);
    for c in 0..3 {
        limits::check_g(g[c]).map_err(|e| format!("`g`: {e}"))?;
        limits::check_eta(eta[c]).map_err(|e| format!("`eta`: {e}"))?;
        for k in ["sigma_a", "sigma_s_prime", "sigma_s"] {
            if let Some(v) = get(k) {
                limits::check_sigma_per_mm(v[c]).map_err(|e| format!("`{k}`: {e}"))?;
            }
        }
        if let Some(v) = get("mfp") {
            limits::check_length_mm(v[c], "a mean free path of")
                .map_err(|e| format!("`mfp`: {e}"))?;
        }
        if let Some(v) = get("rd") {
            if v[c] > 1.0 {
                return Err(format!("`rd`: {} is above 1, which creates energy", v[c]));
            }
        }
    }
    let coefficients: [Coefficients; 3] = match (
        get("sigma_a"),
        get("sigma_s_prime"),
        get("sigma_s"),
        get("rd"),
        get("mfp"),
    ) {
        (Some(sa), Some(ssp), None, None, None) => {
            [0, 1, 2].map(|c| Coefficients::from_reduced(sa[c], ssp[c], g[c], eta[c]))
        }
        (Some(sa), None, Some(ss), None, None) => [0, 1, 2].map(|c| Coefficients {
            sigma_a: sa[c],
            sigma_s: ss[c],
            g: g[c],
            eta: eta[c],
        }),
        (None, None, None, Some(rd), Some(mfp)) => {
            let mut out = [Coefficients {
                sigma_a: 0.0,
                sigma_s: 0.0,
                g: 0.0,
                eta: 1.0,
            }; 3];
            for c in 0..3 {
                out[c] = coefficients_from_reflectance(rd[c], mfp[c], eta[c], g[c], fdr)
                    .ok_or_else(|| format!("rd = {} with η = {} is above what diffusion can reflect, or mfp is zero", rd[c], eta[c]))?;
            }
            out
        }
        _ => {
            return Err(format!(
                "inconsistent parameters: give sigma_a with sigma_s_prime (or sigma_s and g), or rd with mfp; accepted keys: {keys}"
            ));
        }
    };
    if coefficients.iter().any(|c| c.sigma_t_prime() <= 0.0) {
        return Err(
            "the medium neither scatters nor absorbs: give a positive sigma_a or sigma_s".into(),
        );
    }
    let mut spec = ProfileSpec::homogeneous(coefficients);
    spec.fdr = fdr;
    Ok(spec)
}

pub fn to_csv(reports: &[ModelReport]) -> String {
    let mut out = String::from("model,channel,r_mm,R_per_mm2,T_per_mm2\n");
    for m in reports {
        for (ch, c) in m.channels.iter().enumerate() {
            for [r, rv, tv] in &c.radial {
                out += &format!("{},{},{r:e},{rv:e},{tv:e}\n", m.model, ["r", "g", "b"][ch]);
            }
        }
    }
    out
}

pub fn to_text(reports: &[ModelReport]) -> String {
    let mut out = String::new();
    for m in reports {
        out += &format!(
            "{}\n  channel        Rd          Td    mfp (mm)   r_max 99% (mm)\n",
            m.model
        );
        for (ch, c) in m.channels.iter().enumerate() {
            out += &format!(
                "  {:7} {:10.5} {:10.5} {:10.4} {:14.4}\n",
                ["red", "green", "blue"][ch],
                c.total_reflectance,
                c.total_transmittance,
                c.mean_free_path_mm,
                c.r_max_99_mm
            );
        }
        out += "  r (mm)      R red       R green     R blue   (per mm²)\n";
        for i in 0..m.channels[0].radial.len() {
            let r = m.channels[0].radial[i][0];
            out += &format!(
                "  {r:<9.4} {:11.4e} {:11.4e} {:11.4e}\n",
                m.channels[0].radial[i][1], m.channels[1].radial[i][1], m.channels[2].radial[i][1]
            );
        }
    }
    out
}

/// Plots R(r)·r against r on log-log axes, one line per model and channel.
pub fn plot_svg(reports: &[ModelReport], title: &str) -> std::result::Result<String, String> {
    use plotters::prelude::*;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let points = |c: &ChannelReport| -> Vec<(f64, f64)> {
            c.radial
                .iter()
                .filter(|p| p[0] > 0.0 && p[1] * p[0] > 1e-12)
                .map(|p| (p[0], p[1] * p[0]))
                .collect()
        };
        let ymax = reports
            .iter()
            .flat_map(|m| {
                m.channels
                    .iter()
                    .flat_map(|c| points(c).into_iter().map(|p| p.1))
            })
            .fold(1e-9f64, f64::max);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (1e-3f64..30.0f64).log_scale(),
                (ymax * 1e-6..ymax * 2.0).log_scale(),
            )
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("r (mm)")
            .y_desc("R(r)·r (per mm)")
            .x_label_formatter(&|x| format!("{x}"))
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .draw()
            .map_err(|e| e.to_string())?;
        let colours = [
            RGBColor(200, 30, 30),
            RGBColor(30, 150, 40),
            RGBColor(30, 60, 200),
        ];
        for (mi, m) in reports.iter().enumerate() {
            for (ch, c) in m.channels.iter().enumerate() {
                let style = ShapeStyle {
                    color: colours[ch].mix(1.0 - 0.15 * (mi % 4) as f64),
                    filled: false,
                    stroke_width: 1 + (mi % 3) as u32,
                };
                chart
                    .draw_series(LineSeries::new(points(c), style))
                    .map_err(|e| e.to_string())?
                    .label(format!("{} {}", m.model, ["R", "G", "B"][ch]))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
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
