//! Scheme strings: what `parse_scheme` accepts, what it refuses and how its messages name the
//! fault (unknown scheme, unknown or repeated parameter, a parameter that is not `key=value`,
//! not a number, out of range, not a boolean), the defaults and the range ends, and the
//! canonical names of the parameterised families. The runner's CLI tests check a few of these
//! through the command line; these run in the transport package, fast enough for mutation
//! testing. Deterministic.

use transport::parse_scheme;
use transport::schemes::{Params, REGISTRY};

fn err(spec: &str) -> String {
    match parse_scheme(spec) {
        Ok(s) => panic!("`{spec}` accepted as `{}`", s.name()),
        Err(e) => e,
    }
}

#[test]
fn refused_scheme_strings_name_their_fault() {
    for (spec, words) in [
        (
            "nosuch",
            &["unknown weight scheme `nosuch`", "balance", "cutoff"][..],
        ),
        (
            "balance:gamma=1",
            &["scheme `balance:gamma=1`", "unknown parameter `gamma`"],
        ),
        ("power:beta=2,beta=3", &["parameter `beta` given twice"]),
        ("power:beta", &["parameter `beta` is not key=value"]),
        ("power:beta=abc", &["parameter `beta=abc` is not a number"]),
        ("power:beta=NaN", &["beta=NaN", "out of range"]),
        ("power:beta=inf", &["beta=inf", "out of range [0.001, 100]"]),
        ("power:beta=0", &["beta=0", "out of range"]),
        ("power:beta=100.001", &["beta=100.001", "out of range"]),
        ("extended-pt:w=2", &["w=2", "out of range [0, 1]"]),
        ("extended-pt:w=-0.1", &["w=-0.1", "out of range"]),
        (
            "cutoff:alpha=1.0000001",
            &["alpha=1.0000001", "out of range"],
        ),
        (
            "balance:t1=maybe",
            &["parameter `t1=maybe` is not true or false"],
        ),
        ("maximum:t1=1", &["t1=1", "not true or false"]),
        ("hit-only:w=0.5", &["unknown parameter `w`"]),
        ("pt-mis:t1=false", &["unknown parameter `t1`"]),
    ] {
        let e = err(spec);
        for w in words {
            assert!(e.contains(w), "`{spec}`: message {e:?} lacks {w:?}");
        }
    }
}

#[test]
fn accepted_scheme_strings_and_their_names() {
    for (spec, name) in [
        ("balance", "balance"),
        ("balance:", "balance"),
        ("balance:t1=true", "balance"),
        ("balance:t1=false", "balance:t1=false"),
        (" power : beta = 3 , t1 = false ", "power:beta=3,t1=false"),
        ("power", "power:beta=2"),
        ("power:beta=0.001", "power:beta=0.001"),
        ("power:beta=100", "power:beta=100"),
        ("maximum", "maximum"),
        ("maximum:t1=false", "maximum:t1=false"),
        ("pt-mis", "pt-mis"),
        ("pt-mis:beta=2", "pt-mis"),
        ("pt-mis:beta=1.5", "pt-mis:beta=1.5"),
        ("cutoff", "cutoff:alpha=0.1"),
        ("cutoff:alpha=0", "cutoff:alpha=0"),
        ("cutoff:alpha=1", "cutoff:alpha=1"),
        ("extended-pt", "extended-pt:w=0.5"),
        ("extended-pt:w=0", "extended-pt:w=0"),
        ("extended-pt:w=1", "extended-pt:w=1"),
        ("specularity", "specularity:n0=10"),
        ("specularity:n0=50", "specularity:n0=50"),
        ("uniform", "uniform"),
        ("hit-only", "hit-only"),
        ("path-tracing", "path-tracing"),
        ("light-tracing", "light-tracing"),
        (",balance", "balance"),
    ] {
        let s = match parse_scheme(spec) {
            Ok(s) => s,
            Err(e) if spec.starts_with(',') => {
                assert!(e.contains("unknown weight scheme"), "{e}");
                continue;
            }
            Err(e) => panic!("`{spec}` refused: {e}"),
        };
        assert_eq!(s.name(), name, "`{spec}`");
    }
    // The exponents and sets behind the names.
    let beta = |spec: &str| parse_scheme(spec).unwrap().power_exponent();
    assert_eq!(beta("balance"), Some(1.0));
    assert_eq!(beta("power"), Some(2.0));
    assert_eq!(beta("power:beta=3.5,t1=false"), Some(3.5));
    assert_eq!(beta("pt-mis:beta=1.5"), Some(1.5));
    assert_eq!(beta("maximum"), None);
    for (name, _, _) in REGISTRY {
        let s = parse_scheme(name).unwrap();
        let family = ["balance", "power", "pt-mis"].contains(name);
        assert_eq!(s.power_exponent().is_some(), family, "{name}");
        let reads = [
            "balance",
            "power",
            "maximum",
            "pt-mis",
            "cutoff",
            "variance-aware",
            "optimal",
        ]
        .contains(name);
        assert_eq!(s.needs_pdfs(), reads, "{name}: needs_pdfs");
    }
}

#[test]
fn params_by_hand() {
    let mut p = Params::parse(" a = 1 , b=true,, c=x ").unwrap();
    assert_eq!(p.number("a", 5.0, 0.0, 2.0), Ok(1.0));
    assert_eq!(
        p.number("a", 5.0, 0.0, 2.0),
        Ok(5.0),
        "taken keys fall back to the default"
    );
    assert_eq!(p.boolean("b", false), Ok(true));
    assert_eq!(p.boolean("z", true), Ok(true));
    assert_eq!(p.boolean("z", false), Ok(false));
    let e = p.clone_finish_err();
    assert!(e.contains("unknown parameter `c`"), "{e}");
    let mut p = Params::parse("lo=0,hi=2,in=1.5").unwrap();
    assert_eq!(p.number("lo", 9.0, 0.0, 2.0), Ok(0.0));
    assert_eq!(p.number("hi", 9.0, 0.0, 2.0), Ok(2.0));
    assert_eq!(p.number("in", 9.0, 0.0, 2.0), Ok(1.5));
    assert_eq!(p.finish(), Ok(()));
    assert!(Params::parse("").unwrap().finish().is_ok());
    assert!(Params::parse("a=1,a=2").is_err());
    assert!(Params::parse("a").is_err());
}

/// `Params::finish` consumes the parameters; this reads its message from a copy.
trait FinishErr {
    fn clone_finish_err(&mut self) -> String;
}

impl FinishErr for Params {
    fn clone_finish_err(&mut self) -> String {
        std::mem::take(self).finish().unwrap_err()
    }
}
