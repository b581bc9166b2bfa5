//! Canonical scheme names read back: for every registry entry and every numeric parameter of
//! its canonical name, each value the parser accepts gives a scheme whose name parses to the
//! same scheme (`parse(name(x)).name() == name(x)`), at the ends of the ranges and between.
//! Sweeps and results name schemes this way, so a name that does not read back loses results.
//! Deterministic.

use transport::parse_scheme;
use transport::schemes::REGISTRY;

/// Values tried for every numeric parameter: range ends, tiny and huge values, values that are
/// not exact in binary, and values whose f32 rounding leaves the range.
const VALUES: &[&str] = &[
    "0",
    "1e-300",
    "1e-9",
    "1e-7",
    "1e-6",
    "0.000001",
    "1.0000001e-6",
    "0.1",
    "0.3333333333333333",
    "0.5",
    "0.7",
    "1",
    "1.5",
    "2",
    "2.5",
    "3.1415926535",
    "10",
    "123456.789",
    "1e8",
    "999999999",
    "1e9",
    "1e12",
    "1e300",
];

#[test]
fn canonical_names_round_trip_for_every_scheme_and_parameter() {
    let mut checked = 0;
    for (family, _, _) in REGISTRY {
        let canonical = parse_scheme(family).unwrap().name();
        assert_eq!(
            parse_scheme(&canonical).unwrap().name(),
            canonical,
            "{family}: default name"
        );
        // Numeric keys of the canonical name, plus the known numeric keys of the family.
        let keys: Vec<String> = canonical
            .split_once(':')
            .map(|(_, r)| r.split(',').filter_map(|kv| kv.split_once('=')))
            .into_iter()
            .flatten()
            .filter(|(_, v)| v.parse::<f64>().is_ok())
            .map(|(k, _)| k.to_string())
            .chain(["w", "n0", "beta", "alpha"].iter().map(|k| k.to_string()))
            .collect();
        for key in keys {
            for v in VALUES {
                let spec = format!("{family}:{key}={v}");
                let Ok(s) = parse_scheme(&spec) else { continue };
                let name = s.name();
                let back = parse_scheme(&name).unwrap_or_else(|e| {
                    panic!("`{spec}` is named `{name}`, which does not parse: {e}")
                });
                assert_eq!(back.name(), name, "`{spec}`: name does not read back");
                checked += 1;
            }
        }
    }
    // extended-pt w, specularity n0, power beta, cutoff alpha: many accepted values each.
    assert!(checked > 40, "only {checked} accepted parameter values");
}

/// The case found by fuzzing: `specularity:n0=1e-6` was named `n0=0.0000009999999974752427`
/// (the f32 value printed as f64), below the range and so unreadable.
#[test]
fn specularity_at_its_lower_bound_reads_back() {
    let name = parse_scheme("specularity:n0=1e-6").unwrap().name();
    assert_eq!(parse_scheme(&name).unwrap().name(), name);
}

/// `schemes::parameters` lists what each constructor reads: the known parameters of the paper's
/// and Veach's schemes, every default accepted back, every number outside its range refused.
#[test]
fn every_scheme_lists_its_parameters() {
    use transport::schemes::{ParamSpec, REGISTRY, parameters};
    let keys = |name: &str| -> Vec<String> {
        parameters(name)
            .unwrap()
            .iter()
            .map(|p| match p {
                ParamSpec::Number { key, .. } | ParamSpec::Boolean { key, .. } => key.clone(),
            })
            .collect()
    };
    assert_eq!(keys("extended-pt"), ["w"]);
    assert_eq!(keys("specularity"), ["n0"]);
    assert_eq!(keys("balance"), ["t1"]);
    let mut power = keys("power");
    power.sort();
    assert_eq!(power, ["beta", "t1"]);
    assert!(keys("path-tracing").is_empty());
    assert!(parameters("bogus").is_err());
    for (name, _, _) in REGISTRY {
        for p in parameters(name).unwrap() {
            match p {
                ParamSpec::Number {
                    key,
                    default,
                    lo,
                    hi,
                } => {
                    assert!(lo <= default && default <= hi, "{name}:{key}");
                    parse_scheme(&format!("{name}:{key}={default}")).unwrap();
                    if hi.is_finite() {
                        let e = parse_scheme(&format!("{name}:{key}={}", hi + 1.0 + hi.abs()))
                            .err()
                            .unwrap_or_else(|| panic!("{name}:{key} above {hi} accepted"));
                        assert!(e.contains("out of range"), "{e}");
                    }
                }
                ParamSpec::Boolean { key, default } => {
                    parse_scheme(&format!("{name}:{key}={default}")).unwrap();
                    parse_scheme(&format!("{name}:{key}={}", !default)).unwrap();
                }
            }
        }
    }
}
