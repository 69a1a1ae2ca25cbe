use super::*;

mod home {
    use super::*;

    #[test]
    fn home_reads_sitl_format_and_refuses_bad_coordinates() {
        let h: HomeLocation = "-35.363261,149.165230,584,353".parse().unwrap();
        assert_eq!((h.lat_deg, h.lon_deg, h.altitude_m, h.heading_deg), (-35.363261, 149.16523, 584.0, 353.0));
        for bad in ["91,0,0,0", "0,-180.5,0,0", "1,2,3", "a,0,0,0", "0,0,nan,0"] {
            assert!(bad.parse::<HomeLocation>().is_err(), "{bad}");
        }
        assert_eq!("ground".parse::<Start>(), Ok(Start::Ground));
    }
}

mod files {
    use super::*;

    const MIN: &str = "name = \"t\"\nduration_s = 10.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n";

    #[test]
    fn tables_and_names_are_bounded_before_they_are_built() {
        let controllers = format!("controllers = [{}]\n", vec!["\"mpc\""; 1_000_000].join(","));
        let started = std::time::Instant::now();
        let e = Scenario::from_toml_str(&format!("{controllers}{MIN}"), "t").unwrap_err().to_string();
        assert!(e.contains("longer than") && e.len() < 300, "{e}");
        assert!(started.elapsed() < std::time::Duration::from_secs(1), "{:?}", started.elapsed());
        let e = Scenario::from_toml_str(&MIN.replace("\"t\"", &format!("\"{}\"", "n".repeat(10_000))), "t").unwrap_err();
        assert!(e.to_string().contains("`name`") && e.to_string().len() < 300, "{e}");
        let e = Scenario::from_toml_str(&format!("controllers = [\"mpc\", \"lqr\", \"mpc\"]\n{MIN}"), "t").unwrap_err();
        assert!(e.to_string().contains("controllers[2]") && e.to_string().contains("controllers[0]"), "{e}");
        // A parse error on a long line quotes its start only.
        let e = Scenario::from_toml_str(&format!("{MIN}junk = {}\n", "x".repeat(500_000)), "t").unwrap_err().to_string();
        assert!(e.len() < 1000, "{} bytes", e.len());
    }

    #[test]
    fn ramps_parse_into_the_timetable() {
        let s = Scenario::from_toml_str(&format!("{MIN}[[morph]]\nstart_s = 10.0\nend_s = 40.0\nxi = 1.0\n"), "t").unwrap();
        let t = crate::Timetable::of(&s);
        assert!((t.xi_command(25.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn faults_parse() {
        let text = format!(
            "{MIN}[[fault]]\nat_s = 2.0\nkind = \"throttle_loss\"\n[[fault]]\nat_s = 3.0\nkind = \"sensor_noise\"\nairspeed_mps = 0.5\n"
        );
        let s = Scenario::from_toml_str(&text, "t").unwrap();
        assert_eq!(s.fault.len(), 2);
        assert_eq!((s.fault[0].kind, s.fault[0].fraction), (FaultKind::ThrottleLoss, None));
        assert_eq!((s.fault[1].kind, s.fault[1].airspeed_mps), (FaultKind::SensorNoise, 0.5));
    }

    #[test]
    fn inline_missions_parse() {
        let text = format!(
            "{MIN}[[mission_item]]\nkind = \"set_morph\"\nxi = 1.0\n[[mission_item]]\nkind = \"jump\"\ntarget = 0\nrepeat = 2\n"
        );
        let s = Scenario::from_toml_str(&text, "t").unwrap();
        let m = s.mission().unwrap();
        assert_eq!(m.items, vec![MissionCommand::SetMorph { xi: 1.0 }, MissionCommand::Jump { target: 0, repeat: 2 }]);
        assert!(Scenario::from_toml_str(MIN, "t").unwrap().mission().is_none());
    }

    #[test]
    fn errors_name_the_key() {
        let cases = [
            (format!("{MIN}[[morph]]\nstart_s = 1.0\nend_s = 2.0\nxi = 1.5\n"), "morph[0].xi"),
            (MIN.replace("duration_s = 10.0", "duration_s = -1.0"), "duration_s"),
            (format!("{MIN}[[disturbance]]\nkind = \"periodic\"\nperiod_s = 0.0\n"), "disturbance[0].period_s"),
            (MIN.replacen("name", "controllers = [\"pid\"]\nname", 1), "controllers[0]"),
            (MIN.replace("airspeed_mps = 40.0", "airspeed = 40.0"), "airspeed"),
            (format!("{MIN}[[disturbance]]\nkind = \"sine\"\n"), "sine"),
            (format!("{MIN}[[pass]]\nmax_abs_dev = {{ altitude_m = nan }}\n"), "pass[0].max_abs_dev.altitude_m"),
            (format!("{MIN}[[mission_item]]\nkind = \"change_speed\"\nairspeed_mps = 90.0\n"), "mission_item[0]"),
            (format!("{MIN}[[mission_item]]\nkind = \"warp\"\n"), "warp"),
            (format!("{MIN}[[pass]]\naltitude_band_m = [5.0, 1.0]\n"), "pass[0].altitude_band_m"),
            (format!("{MIN}[[fault]]\nat_s = 20.0\nkind = \"morph_jam\"\n"), "fault[0].at_s"),
            (format!("{MIN}[[fault]]\nat_s = 1.0\nkind = \"elevator_limited\"\n"), "fault[0].fraction"),
            (format!("{MIN}[[fault]]\nat_s = 1.0\nkind = \"throttle_loss\"\nfraction = 1.5\n"), "fault[0].fraction"),
            (format!("{MIN}[[fault]]\nat_s = 1.0\nkind = \"morph_jam\"\naltitude_m = 1.0\n"), "fault[0].altitude_m"),
            (format!("{MIN}[[fault]]\nat_s = 1.0\nkind = \"sensor_noise\"\naltitude_m = nan\n"), "fault[0].altitude_m"),
            (format!("{MIN}[[fault]]\nat_s = 1.0\nkind = \"meteor\"\n"), "meteor"),
            (format!("{MIN}[[fault]]\nat_s = 5.0\nkind = \"clear\"\n[[fault]]\nat_s = 1.0\nkind = \"clear\"\n"), "fault[1].at_s"),
        ];
        for (text, key) in cases {
            let err = Scenario::from_toml_str(&text, "bad.toml").unwrap_err().to_string();
            assert!(err.contains(key) && err.contains("bad.toml"), "expected {key} in: {err}");
        }
    }

    #[test]
    fn mission_files_load_from_a_scenario_or_alone() {
        let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        let scenario_path = examples.join("scenario.toml");
        let text = format!("mission_file = \"rectangle.plan\"\n{MIN}");
        let s = Scenario::from_toml_str(&text, &scenario_path.display().to_string()).expect("scenario");
        let m = s.mission.expect("mission loaded");
        assert_eq!(m.mission.items.len(), 8);
        let alone = Scenario::from_file(&examples.join("rectangle.waypoints")).expect("wrapped");
        assert_eq!(alone.name, "rectangle");
        assert_eq!(alone.initial.altitude_m, 5000.0);
        assert_eq!(alone.mission.map(|f| f.mission), Some(m.mission));
        let missing = format!("mission_file = \"nope.plan\"\n{MIN}");
        let err = Scenario::from_toml_str(&missing, &scenario_path.display().to_string()).unwrap_err().to_string();
        assert!(err.contains("nope.plan"), "{err}");
    }
}
