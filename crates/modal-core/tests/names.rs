//! Every name enum round-trips through `Display` and `FromStr`, and an
//! unknown name is an `UnknownName` listing the canonical names.

use modal_core::analysis::filters::BandKind;
use modal_core::analysis::robust::DistributionKind;
use modal_core::design::allocation::AllocationMethod;
use modal_core::design::force_limit::FamilyName;
use modal_core::design::imsc::KeptFrequency;
use modal_core::design::placement::Criterion;
use modal_core::error::ArgumentError;
use modal_core::model::Dof;
use modal_core::plant::Quantity;
use modal_core::sim::lsim::LsimMethod;
use modal_core::sim::{ChirpKind, Method};
use modal_core::structures::{BeamTheory, EndCondition};
use std::fmt::Display;
use std::str::FromStr;

fn round_trip<T>(names: &[&str])
where
    T: FromStr<Err = ArgumentError> + Display,
{
    for name in names {
        let v: T = name.parse().unwrap();
        assert_eq!(&v.to_string(), name);
        assert_eq!(v.to_string(), name.to_uppercase().parse::<T>().unwrap().to_string());
    }
    match "no-such-name".parse::<T>() {
        Err(ArgumentError::UnknownName { name, expected, .. }) => {
            assert_eq!(name, "no-such-name");
            for n in names {
                assert!(expected.contains(&format!("{n:?}")), "{n} not in {expected}");
            }
        }
        _ => panic!("an unknown name parsed"),
    }
}

#[test]
fn names_round_trip() {
    round_trip::<Method>(Method::NAMES);
    round_trip::<LsimMethod>(&["ode1", "ode4", "ode8", "zoh", "foh"]);
    round_trip::<ChirpKind>(ChirpKind::NAMES);
    round_trip::<AllocationMethod>(AllocationMethod::NAMES);
    round_trip::<Criterion>(Criterion::NAMES);
    round_trip::<Dof>(Dof::NAMES);
    round_trip::<Quantity>(Quantity::NAMES);
    round_trip::<EndCondition>(EndCondition::NAMES);
    round_trip::<BeamTheory>(BeamTheory::NAMES);
    round_trip::<DistributionKind>(DistributionKind::NAMES);
    round_trip::<KeptFrequency>(KeptFrequency::NAMES);
    round_trip::<FamilyName>(FamilyName::NAMES);
    round_trip::<BandKind>(BandKind::NAMES);
}

#[test]
fn aliases_parse_to_their_canonical_name() {
    assert_eq!(
        "saturation".parse::<AllocationMethod>().unwrap().to_string(),
        "saturate"
    );
    assert_eq!("rk4".parse::<Method>().unwrap(), Method::Rk4);
    assert_eq!("geometric_mean".parse::<Criterion>().unwrap(), Criterion::GeometricMean);
    assert_eq!("worst_mode".parse::<Criterion>().unwrap(), Criterion::WorstMode);
    assert_eq!("imsc_damping".parse::<FamilyName>().unwrap(), FamilyName::ImscDamping);
    assert_eq!("lqr".parse::<FamilyName>().unwrap().to_string(), "coupled-lqr");
    assert_eq!("logarithmic".parse::<ChirpKind>().unwrap(), ChirpKind::Logarithmic);
    assert_eq!(
        "euler_bernoulli".parse::<BeamTheory>().unwrap(),
        BeamTheory::EulerBernoulli
    );
    assert_eq!("T3".parse::<Dof>().unwrap(), Dof::Z);
    assert_eq!("vel".parse::<Quantity>().unwrap(), Quantity::Velocity);
    let e = "greedy"
        .parse::<AllocationMethod>()
        .unwrap_err()
        .with_arg("control.allocation");
    assert_eq!(
        e.to_string(),
        "`control.allocation`: unknown \"greedy\", expected \"saturate\" or \"qp\""
    );
}
