//! The paper-checks registry: it parses, every claim is well formed, and every test it names
//! exists in the suite.

use std::path::Path;

use qsr_sched::paper_checks::{checks, CheckRef, Registry, Status};

fn registry() -> Registry {
    Registry::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("paper-checks/claims.toml")).unwrap()
}

#[test]
fn every_named_test_exists() {
    let missing = registry().missing_tests(Path::new(env!("CARGO_MANIFEST_DIR")));
    assert!(
        missing.is_empty(),
        "registry entries name tests that do not exist: {missing:?}"
    );
}

#[test]
fn every_runner_check_exists_and_every_check_is_used() {
    let reg = registry();
    let mut used = std::collections::HashSet::new();
    for c in &reg.claims {
        if let CheckRef::Runner(n) = c.check_ref().unwrap() {
            assert!(checks::exists(&n), "{}: unknown runner check {n}", c.id);
            used.insert(n);
        }
    }
    for (name, _) in checks::CHECKS {
        assert!(
            used.contains(*name),
            "runner check {name} is not referenced by any claim"
        );
    }
}

#[test]
fn refuted_and_unverifiable_claims_carry_their_evidence() {
    for c in registry().claims {
        if matches!(
            c.status,
            Status::Refuted | Status::NotReproduced | Status::NotCheckable | Status::Reproduced
        ) {
            assert!(c.evidence.len() > 20, "{} needs evidence", c.id);
        }
    }
}

#[test]
fn malformed_registries_are_rejected() {
    let ok = r#"[[claim]]
id = "a"
section = "II"
label = "x"
statement = "s"
check = "test:tests/core/supply.rs::f"
status = "confirmed"
evidence = ""
"#;
    assert!(Registry::parse(ok, "t").is_ok());
    let dup = format!("{ok}{ok}");
    assert!(Registry::parse(&dup, "t")
        .unwrap_err()
        .to_string()
        .contains("duplicate"));
    assert!(Registry::parse(&ok.replace("confirmed", "maybe"), "t").is_err());
    assert!(Registry::parse(
        &ok.replace("test:tests/core/supply.rs::f", "runner:no-such-check"),
        "t"
    )
    .unwrap_err()
    .to_string()
    .contains("unknown runner check"));
    assert!(Registry::parse(&ok.replace("test:tests/core/supply.rs::f", "shell:ls"), "t").is_err());
    assert!(Registry::parse(
        &ok.replace("status = \"confirmed\"", "status = \"refuted\""),
        "t"
    )
    .unwrap_err()
    .to_string()
    .contains("evidence"));
    assert!(Registry::parse(&ok.replace("evidence", "colour"), "t").is_err());
    assert!(Registry::parse("not toml [[", "t").is_err());
}
