//! Bad URDFs give errors that name the input and the fault.

mod common;

use hand::{HandError, HandModel, HandOptions, Urdf};

fn robot(body: &str) -> String {
    format!(r#"<robot name="r">{body}</robot>"#)
}

const LINKS: &str = r#"<link name="a"/><link name="b"/><link name="c"/>"#;

fn joint(name: &str, parent: &str, child: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><limit lower="-1" upper="1"/></joint>"#
    )
}

fn err_of(text: &str) -> String {
    let e = Urdf::parse(text, "test.urdf")
        .and_then(|u| HandModel::from_urdf(&u, &HandOptions::default()).map(|_| ()))
        .unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("test.urdf"),
        "error does not name the input: {s}"
    );
    s
}

#[test]
fn structural_faults() {
    let cycle = robot(&format!(
        "{LINKS}{}{}{}",
        joint("j1", "a", "b"),
        joint("j2", "b", "c"),
        joint("j3", "c", "b")
    ));
    assert!(err_of(&cycle).contains("child of two joints"));
    let pure_cycle = robot(&format!(
        r#"<link name="root"/>{LINKS}{}{}{}"#,
        joint("j0", "root", "a"),
        joint("j1", "b", "c"),
        joint("j2", "c", "b")
    ));
    assert!(
        err_of(&pure_cycle).contains("cycle"),
        "{}",
        err_of(&pure_cycle)
    );
    let two_roots = robot(&format!("{LINKS}{}", joint("j1", "a", "b")));
    assert!(err_of(&two_roots).contains("several root links"));
    let dangling = robot(&format!(
        "{LINKS}{}{}",
        joint("j1", "a", "b"),
        joint("j2", "b", "zz")
    ));
    assert!(err_of(&dangling).contains("unknown link \"zz\""));
    let dup = robot(&format!(r#"{LINKS}<link name="a"/>"#));
    assert!(err_of(&dup).contains("duplicate link"));
    assert!(err_of("<robot><link").contains("invalid XML"));
    assert!(err_of("<notarobot/>").contains("expected <robot>"));
    assert!(err_of("<robot/>").contains("no <link>"));
}

#[test]
fn attribute_faults() {
    let bad_type = robot(
        r#"<link name="a"/><link name="b"/><joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>"#,
    );
    assert!(err_of(&bad_type).contains("unsupported type \"floating\""));
    let no_limit = robot(
        r#"<link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>"#,
    );
    assert!(err_of(&no_limit).contains("has no <limit>"));
    let nan = robot(
        r#"<link name="a"/><link name="b"/><joint name="j" type="fixed"><origin xyz="0 nan 0"/><parent link="a"/><child link="b"/></joint>"#,
    );
    let s = err_of(&nan);
    assert!(
        s.contains("not a finite number") && s.contains("line 1"),
        "{s}"
    );
    let bad_box = robot(
        r#"<link name="a"><collision><geometry><box size="1 2"/></geometry></collision></link>"#,
    );
    assert!(err_of(&bad_box).contains("three numbers"));
    let neg = robot(
        r#"<link name="a"><visual><geometry><sphere radius="-1"/></geometry></visual></link>"#,
    );
    assert!(err_of(&neg).contains("must be positive"));
}

#[test]
fn missing_mesh_names_the_file() {
    let path = common::tmp("missing_mesh.urdf");
    std::fs::write(
        &path,
        robot(r#"<link name="a"><visual><geometry><mesh filename="meshes/nowhere.obj" scale="0.1 0.1 0.1"/></geometry></visual></link>"#),
    )
    .unwrap();
    let e = HandModel::from_urdf_file(&path, &HandOptions::default()).unwrap_err();
    let s = e.to_string();
    assert!(
        s.contains("nowhere.obj")
            && s.contains("does not exist")
            && s.contains("missing_mesh.urdf"),
        "{s}"
    );
    let pkg = robot(
        r#"<link name="a"><visual><geometry><mesh filename="package://no_such_pkg/m.obj"/></geometry></visual></link>"#,
    );
    std::fs::write(&path, pkg).unwrap();
    let s = HandModel::from_urdf_file(&path, &HandOptions::default())
        .unwrap_err()
        .to_string();
    assert!(s.contains("no_such_pkg"), "{s}");
    let e =
        HandModel::from_urdf_file(common::tmp("absent.urdf"), &HandOptions::default()).unwrap_err();
    assert!(matches!(e, HandError::Io { .. }));
}

#[test]
fn bad_grasps_are_refused() {
    let hand = HandModel::shadowhand().unwrap();
    assert!(matches!(
        hand.link_poses(&[0.0; 32]),
        Err(HandError::Shape { .. })
    ));
    let mut g = vec![0.0; 33];
    g[3] = 1.0;
    g[7] = 1.0;
    g[20] = f64::INFINITY;
    assert!(matches!(
        hand.link_poses(&g),
        Err(HandError::NonFinite { .. })
    ));
    assert!(hand.points_with_jacobian(&g[..], &[]).is_err());
}
