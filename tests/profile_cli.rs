//! `lucent profile` end to end: numbers match the library, outputs are well-formed, and bad
//! materials get a clear error.

mod common;
use common::lucent;

#[test]
fn json_totals_match_the_library_and_the_published_table() {
    let (code, out, err) = lucent(&[
        "profile",
        "marble",
        "--model",
        "dipole",
        "--model",
        "better-dipole",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rd: Vec<f64> = (0..3)
        .map(|c| v[0]["channels"][c]["total_reflectance"].as_f64().unwrap())
        .collect();
    // Jensen et al. 2001 publish marble's Rd as (0.83, 0.79, 0.75).
    for (got, published) in rd.iter().zip([0.83, 0.79, 0.75]) {
        assert!((got - published).abs() < 0.005, "{got} vs {published}");
    }
    let spec = lucent::profile::ProfileSpec::homogeneous(
        lucent::profile::presets::jensen_2001()["marble"].coefficients(),
    );
    let better = spec
        .build(lucent::profile::ModelKind::BetterDipole)
        .unwrap();
    assert!(
        (v[1]["channels"][1]["total_reflectance"].as_f64().unwrap()
            - better.channels[1].total_reflectance())
        .abs()
            < 1e-12
    );
}

#[test]
fn csv_plot_and_artist_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let plot = dir.path().join("p.svg");
    let (code, out, err) = lucent(&[
        "profile",
        "rd=[0.8,0.6,0.4]",
        "mfp=[1.0,0.5,0.25]",
        "eta=1.4",
        "--model",
        "dipole",
        "--model",
        "burley",
        "--csv",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("model,channel,r_mm,R_per_mm2,T_per_mm2\n"));
    assert!(out.lines().count() > 100);
    let svg = std::fs::read_to_string(&plot).unwrap();
    assert!(
        svg.contains("<svg") && svg.contains("R(r)·r"),
        "not an SVG plot"
    );
    // The artist's pair round-trips through the dipole: the dipole's Rd is the one asked for.
    let (_, json, _) = lucent(&[
        "profile",
        "rd=[0.8,0.6,0.4]",
        "mfp=[1.0,0.5,0.25]",
        "eta=1.4",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    for (c, want) in [0.8, 0.6, 0.4].iter().enumerate() {
        assert!((v[0]["channels"][c]["total_reflectance"].as_f64().unwrap() - want).abs() < 1e-9);
    }
}

#[test]
fn slabs_and_stacks() {
    let (code, out, err) = lucent(&[
        "profile",
        "skimmilk",
        "--model",
        "multipole",
        "--thickness",
        "2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (r, t) = (
        v[0]["channels"][0]["total_reflectance"].as_f64().unwrap(),
        v[0]["channels"][0]["total_transmittance"].as_f64().unwrap(),
    );
    assert!(r > 0.0 && t > 0.0 && r + t <= 1.0, "R {r} T {t}");
    let (code, _, err) = lucent(&[
        "profile",
        "skin-3layer",
        "--model",
        "layered",
        "--model",
        "gaussians",
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn bad_materials_list_what_is_accepted() {
    let (code, _, err) = lucent(&["profile", "marbel"]);
    assert_ne!(code, 0);
    assert!(
        err.contains("marbel")
            && err.contains("marble")
            && err.contains("skin-3layer")
            && err.contains("fix:"),
        "{err}"
    );
    let (code, _, err) = lucent(&["profile", "sigma_a=0.01", "rd=0.5"]);
    assert_ne!(code, 0);
    assert!(
        err.contains("inconsistent parameters") && err.contains("accepted keys"),
        "{err}"
    );
    let (code, _, err) = lucent(&["profile", "sigma_a=-1", "sigma_s_prime=1"]);
    assert_ne!(code, 0);
    assert!(err.contains("non-negative"), "{err}");
    let (code, _, err) = lucent(&["profile", "marble", "--model", "multipole"]);
    assert_ne!(code, 0);
    assert!(err.contains("thickness"), "{err}");
    let (code, _, err) = lucent(&["profile", "marble", "--model", "gaussians"]);
    assert_ne!(code, 0);
    assert!(err.contains("only the skin preset"), "{err}");
    assert!(!err.contains("panicked"));
}
