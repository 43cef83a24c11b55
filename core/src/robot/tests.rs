use super::*;

const CONFIG: &str = include_str!("../../../assets/robots/h1/h1.toml");
const URDF: &str = include_str!("../../../assets/robots/h1/h1.urdf");

#[test]
fn h1_has_the_hover_layout() {
    let model = RobotModel::h1();
    assert_eq!(model.bodies.len(), 20);
    assert_eq!(model.num_joints(), 19);
    assert_eq!(model.num_keypoints(), 23);
    assert_eq!(model.joints[0].name, "left_hip_yaw");
    assert_eq!(model.joints[10].name, "torso");
    assert_eq!(model.joints[18].name, "right_elbow");
    assert!(model.joints[..10].iter().all(|j| j.lower_body));
    assert!(model.joints[10..].iter().all(|j| !j.lower_body));
    assert_eq!(model.keypoints.iter().filter(|k| k.lower_body).count(), 11);
    assert_eq!(model.feet.len(), 2);
}

#[test]
fn h1_masses_and_limits_follow_the_model() {
    let model = RobotModel::h1();
    // Unitree's MJCF totals 51.44 kg.
    assert!((model.total_mass() - 51.443).abs() < 0.01, "{}", model.total_mass());
    let knee = &model.joints[model.joint_index("left_knee").unwrap()];
    assert_eq!((knee.lower, knee.upper, knee.effort), (-0.26, 2.05, 300.0));
    assert_eq!(
        (knee.stiffness, knee.damping, knee.default_position),
        (200.0, 5.0, 0.79)
    );
    let ankle = &model.joints[model.joint_index("right_ankle").unwrap()];
    assert_eq!((ankle.stiffness, ankle.damping, ankle.effort), (20.0, 4.0, 40.0));
    let elbow = &model.joints[model.joint_index("left_elbow").unwrap()];
    assert_eq!((elbow.stiffness, elbow.damping, elbow.effort), (40.0, 10.0, 18.0));
}

#[test]
fn extended_keypoints_are_frames_on_their_bodies() {
    let model = RobotModel::h1();
    let hand = &model.keypoints[model.keypoint_index("left_hand_keypoint").unwrap()];
    assert_eq!(model.bodies[hand.body].name, "left_elbow_link");
    assert_eq!(hand.offset, DVec3::new(0.3, 0.0, 0.0));
    let head = &model.keypoints[model.keypoint_index("head_keypoint").unwrap()];
    assert_eq!(model.bodies[head.body].name, "pelvis");
    assert!(!head.lower_body);
}

#[test]
fn parents_precede_children() {
    let model = RobotModel::h1();
    for (i, b) in model.bodies.iter().enumerate() {
        if let Some(p) = b.parent {
            assert!(p < i, "{}", b.name);
        }
    }
    assert!(model.is_ancestor(0, model.body_index("right_elbow_link").unwrap()));
    assert!(!model.is_ancestor(
        model.body_index("torso_link").unwrap(),
        model.body_index("left_knee_link").unwrap()
    ));
}

#[test]
fn unknown_joint_in_config_is_refused_by_name() {
    let config = CONFIG.replace(
        "\"left_knee\", \"left_ankle\",\n  \"right",
        "\"left_kneee\", \"left_ankle\",\n  \"right",
    );
    let e = RobotModel::from_texts(&config, "h1.toml", URDF, "h1.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("h1.toml") && e.contains("left_kneee"), "{e}");
}

#[test]
fn ambiguous_gain_key_is_refused() {
    let config = CONFIG.replace("[pd.stiffness]\n", "[pd.stiffness]\nleft = 1.0\n");
    let e = RobotModel::from_texts(&config, "h1.toml", URDF, "h1.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("several keys"), "{e}");
}

#[test]
fn unknown_config_field_is_refused_with_its_line() {
    let config = format!("spawn_heigth = 1.0\n{CONFIG}");
    let e = RobotModel::from_texts(&config, "h1.toml", URDF, "h1.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("spawn_heigth") && e.contains("line"), "{e}");
}

#[test]
fn default_pose_outside_limits_is_refused() {
    let config = CONFIG.replace("left_knee = 0.79", "left_knee = 3.0");
    let e = RobotModel::from_texts(&config, "h1.toml", URDF, "h1.urdf")
        .unwrap_err()
        .to_string();
    assert!(e.contains("default_pose.left_knee"), "{e}");
}

#[test]
fn loads_from_files_relative_to_the_config() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/robots/h1/h1.toml");
    let model = RobotModel::from_config_file(&path).unwrap();
    assert_eq!(model.num_joints(), 19);
    let missing = RobotModel::from_config_file(Path::new("/nonexistent/robot.toml")).unwrap_err();
    assert!(missing.to_string().contains("/nonexistent/robot.toml"));
}

#[test]
fn fixed_links_with_mass_are_folded_into_their_parent() {
    let urdf = r#"<robot name="r">
      <link name="base"><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <link name="weight"><inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
      <joint name="w" type="fixed"><origin xyz="2 0 0"/><parent link="base"/><child link="weight"/></joint>
    </robot>"#;
    let config = "name = \"r\"\nurdf = \"r.urdf\"\nspawn_height = 1.0\njoints = []\nkeypoints = [\"weight\"]\nfeet = []\n[pd]\nstiffness = {}\ndamping = {}\n";
    let model = RobotModel::from_texts(config, "r.toml", urdf, "r.urdf").unwrap();
    assert_eq!(model.bodies.len(), 1);
    let i = &model.bodies[0].inertial;
    assert_eq!(i.mass, 2.0);
    assert_eq!(i.center_of_mass, DVec3::new(1.0, 0.0, 0.0));
    // Parallel axis: each 1 kg point 1 m from the centre adds 1 about y and z.
    assert!((i.inertia.y_axis.y - 3.0).abs() < 1e-12 && (i.inertia.x_axis.x - 1.0).abs() < 1e-12);
    assert_eq!(model.keypoints[0].offset, DVec3::new(2.0, 0.0, 0.0));
}
