//! `C3Options::sdp` (`SdpSettings`): read from JSON and TOML with defaults for what is left
//! out, validated with errors that name the field, and used by the `sdp-*` projections that
//! `ProjectionMethod::build` makes.

use c3_admm::projection::sdp::{
    DEFAULT_ORDER2_MAX_CLIQUE, SdpProjection, SdpRelaxationKind, SdpSettings, TightOptions,
};
use c3_admm::{C3Error, C3Options, ProjectionMethod, ProjectionProblem};

fn pivot(k: usize) -> ProjectionProblem {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/pivot_projections_public.json");
    let text = std::fs::read_to_string(path).expect("public data");
    let mut values: Vec<serde_json::Value> = serde_json::from_str(&text).expect("json");
    serde_json::from_value(values.swap_remove(k)).expect("projection problem")
}

#[test]
fn files_give_any_subset_of_the_sdp_settings() {
    let o: C3Options = serde_json::from_str(
        r#"{"projection": "sdp-tight",
            "sdp": {"ipm": {"max_iter": 80, "tol_gap": 1e-9},
                    "tight": {"rlt": false, "order2": true, "order2_max_clique": 6}}}"#,
    )
    .expect("json");
    assert_eq!(o.projection, ProjectionMethod::SdpTight);
    assert_eq!(o.sdp.ipm.max_iter, 80);
    assert_eq!(o.sdp.ipm.tol_gap, 1e-9);
    let d = SdpSettings::default();
    assert_eq!(o.sdp.ipm.tol_feas, d.ipm.tol_feas);
    assert!(!o.sdp.ipm.scale, "the SDP default (no row scaling) is kept");
    assert_eq!(
        o.sdp.tight,
        TightOptions { rlt: false, order2: true, order2_max_clique: 6, ..TightOptions::default() }
    );
    assert_eq!(o.sdp.feas_tol, d.feas_tol);
    assert!(o.validate().is_ok());

    let t: C3Options = toml::from_str(
        "projection = \"sdp-lcp\"\n[sdp]\nrank_tol = 1e-5\n[sdp.tight]\nbounds = true\n",
    )
    .expect("toml");
    assert_eq!(t.sdp.rank_tol, 1e-5);
    assert!(t.sdp.tight.bounds && t.sdp.tight.per_pair && t.sdp.tight.rlt && !t.sdp.tight.order2);
    assert_eq!(t.sdp.tight.order2_max_clique, DEFAULT_ORDER2_MAX_CLIQUE);
    let t: C3Options = toml::from_str("[sdp.ipm]\nmax_iter = 50\n").expect("toml");
    assert_eq!((t.sdp.ipm.max_iter, t.sdp.ipm.scale), (50, false));
    let j: C3Options = serde_json::from_str(r#"{"sdp": {"ipm": {"scale": true}}}"#).expect("json");
    assert!(j.sdp.ipm.scale && j.sdp.ipm.max_iter == d.ipm.max_iter);
    assert_eq!(C3Options::default().sdp, d);
    // Round trip.
    let back: C3Options =
        serde_json::from_str(&serde_json::to_string(&o).expect("ser")).expect("de");
    assert_eq!(back, o);
}

#[test]
fn bad_sdp_settings_are_typed_errors_naming_the_field() {
    let cases: Vec<(&str, SdpSettings)> = vec![
        (
            "sdp.tight.order2_max_clique",
            SdpSettings {
                tight: TightOptions { order2_max_clique: 0, ..TightOptions::default() },
                ..SdpSettings::default()
            },
        ),
        (
            "sdp.tight.order2_max_clique",
            SdpSettings {
                tight: TightOptions { order2_max_clique: 61, ..TightOptions::default() },
                ..SdpSettings::default()
            },
        ),
        ("sdp.feas_tol", SdpSettings { feas_tol: -1.0, ..SdpSettings::default() }),
    ];
    for (field, s) in cases {
        let o = C3Options { sdp: s.clone(), ..C3Options::default() };
        match o.validate() {
            Err(C3Error::Parameter { name, .. }) => assert_eq!(name, field),
            other => panic!("{field}: expected a parameter error, got {other:?}"),
        }
        match ProjectionMethod::SdpTight.build(pivot(0).setup().clone(), &o) {
            Err(C3Error::Parameter { name, .. }) => assert_eq!(name, field),
            Err(e) => panic!("{field}: wrong error {e}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
    let mut o = C3Options::default();
    o.sdp.ipm.max_iter = 0;
    assert!(matches!(o.validate(), Err(C3Error::ProjectionSetup { .. })));
}

/// `ProjectionMethod::build` hands `C3Options::sdp` to the projection: with RLT off the
/// bound is the (weaker) per-pair bound of a directly built projection with those settings,
/// not the default's.
#[test]
fn projection_method_uses_the_options_sdp_settings() {
    let p = pivot(0);
    let per_pair = SdpSettings {
        tight: TightOptions { rlt: false, ..TightOptions::default() },
        ..SdpSettings::default()
    };
    let o = C3Options { sdp: per_pair.clone(), ..C3Options::default() };
    let via_options = p.solve(ProjectionMethod::SdpTight, &o).expect("solve");
    let default = p.solve(ProjectionMethod::SdpTight, &C3Options::default()).expect("solve");
    let mut direct =
        SdpProjection::new(p.setup().clone(), SdpRelaxationKind::Tight, per_pair).expect("new");
    let rep = direct.solve(p.z());
    let (a, b) = (via_options.lower_bound.expect("bound"), rep.lower_bound.expect("bound"));
    assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "{a} vs {b}");
    let full = default.lower_bound.expect("bound");
    assert!(full > a + 1e-3 * (1.0 + full.abs()), "RLT {full} should beat per-pair {a} here");
}
