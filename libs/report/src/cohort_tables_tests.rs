use super::*;
use crate::test_support::cohort;

#[test]
fn cohort_md_has_table3_with_the_papers_numbers_and_the_failure() {
    let md = cohort_markdown(&cohort());
    assert!(md.contains("5 cases with a report, 1 failed."));
    // Adult trileaflet TEE: direct 3.00 ± 1.00, proposed 11/6 ± sqrt(7/12) = 1.83 ± 0.76,
    // improvement 1 − 11/18 = 38.9 %, worst −33.3 %; HD95 = 2·MSD; Dice 0.5 / 0.7 (SD 0);
    // the paper's row: 11, 2.52 ± 0.56, 1.68 ± 0.52, 1 − 1.68/2.52 = 33 %.
    let row = "| Adult trileaflet | 4D TEE | 3/3 | 3.00 ± 1.00 | 1.83 ± 0.76 | 38.9 % | -33.3 % | 6.00 ± 2.00 | \
               3.67 ± 1.53 | 0.500 ± 0.000 | 0.700 ± 0.000 | 11 | 2.52 ± 0.56 | 1.68 ± 0.52 | 33 % |";
    assert!(md.contains(row), "{md}");
    // Bicuspid without evaluation; pediatric with one case (no SD).
    assert!(
        md.contains(
            "| Adult bicuspid | 4D TEE | 0/1 | – | – | – | – | – | – | – | – | 3 | 3.69 ± 0.34 | 2.04 ± 0.59 | 45 % |"
        ),
        "{md}"
    );
    assert!(md.contains("| Pediatric | 4D CT | 1/1 | 6.00 | 3.00 | 50.0 % | -50.0 % |"), "{md}");
    // All: direct 3.75 ± sqrt(8.75/3) = 1.71; proposed (1 + 2 + 2.5 + 3)/4 = 2.125, exact in binary,
    // which Rust's formatting rounds half to even: "2.12".
    assert!(md.contains("| All patients | TEE & CT | 4/5 | 3.75 ± 1.71 | 2.12 ± "), "{md}");
    assert!(md.contains("| 20 | 3.70 ± 2.30 | 2.23 ± 1.27 | 40 % |"), "{md}");
    assert!(md.contains("| All groups | 4D TEE | 3/4 | 3.00 ± 1.00 | 1.83 ± 0.76 | 38.9 % |"), "{md}");
    assert!(md.contains("| All groups | 4D CT | 1/1 | 6.00 | 3.00 | 50.0 % | -50.0 % | 12.00 | 6.00 | 0.500 | 0.700 | – | – | – | 46 % |"), "{md}");
    // Table 4 rows and the failure.
    assert!(
        md.contains("| T2 | Adult trileaflet / 4D TEE | exact | 3.00 | 2.00 | 12.0 (2.0 & 32.0) | 7.0 (-3.0 & 27.0) |"),
        "{md}"
    );
    assert!(
        md.contains("| TAV-A | Adult trileaflet / 4D TEE | 1.96 | 1.23 | 11.7 (2.15 & 30.9) | -3.6 (-12.2 & 8.0) |"),
        "{md}"
    );
    assert!(
        md.contains("## Failed cases\n\n| Case | Error |\n|---|---|\n| BROKEN | open_image: no such file |"),
        "{md}"
    );
    // Fig. 7 values: trileaflet L areal mean 7.0 [−5.0, 29.0], next to the paper's 5.9 and 17.3.
    assert!(
        md.contains(
            "| Adult trileaflet | L | 3 | 7.0 [-5.0, 29.0] | 15.0 [5.0, 35.0] | 12.0 [2.0, 32.0] | 5.9 | 17.3 |"
        ),
        "{md}"
    );
}

#[test]
fn csv_files_have_one_row_per_case_mode_and_leaflet_and_the_failure() {
    let c = cohort();
    let csv = cohort_cases_csv(&c);
    let lines: Vec<&str> = csv.lines().collect();
    let columns = lines[0].split(',').count();
    assert_eq!(columns, 23);
    assert!(lines.iter().all(|l| l.split(',').count() == columns), "every row has every column");
    // 1 failure + 5 cases × 2 modes × 4 leaflet keys.
    assert_eq!(lines.len(), 1 + 1 + 5 * 2 * 4);
    assert_eq!(lines[1], format!("BROKEN,,,failed,open_image: no such file{}", ",".repeat(18)));
    let t1_exact_l = lines.iter().find(|l| l.starts_with("T1,") && l.contains(",exact,L,")).unwrap();
    assert_eq!(
        *t1_exact_l,
        "T1,adult-trileaflet,tee,ok,,2,4,0.5,1,2,0.7,0.5,exact,L,0.05,-0.05,0.25,0.12,0.019999999999999990,0.32,\
         0.15,0.04999999999999999,0.35"
            .replace("0.019999999999999990", &format!("{}", 0.12f64 - 0.1))
            .replace("0.04999999999999999", &format!("{}", 0.15f64 - 0.1))
            .replace("-0.05", &format!("{}", 0.05f64 - 0.1))
            .replace(",0.25,", &format!(",{},", 0.05f64 + 0.2))
            .replace(",0.32,", &format!(",{},", 0.12f64 + 0.2))
            .replace(",0.35", &format!(",{}", 0.15f64 + 0.2))
    );
    let groups = cohort_groups_csv(&c);
    let g: Vec<&str> = groups.lines().collect();
    assert_eq!(g.len(), 1 + 3 + 2 + 1);
    assert!(g[1].starts_with("adult-trileaflet,tee,3,3,3,1,"), "{}", g[1]);
    assert!(g[2].starts_with("adult-bicuspid,tee,1,0,,,,,,,"), "{}", g[2]);
    assert!(g[6].starts_with("all,all,5,4,3.75,"), "{}", g[6]);
}

#[test]
fn write_cohort_writes_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let c = cohort();
    let files = write_cohort(dir.path(), &c).unwrap();
    let json: Cohort = serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();
    assert!(json == c, "cohort.json does not read back equal");
    assert!(std::fs::read_to_string(&files.markdown).unwrap().starts_with("# valvetrack cohort"));
    for png in &files.strain_figures {
        assert!(std::fs::read(png).unwrap().starts_with(b"\x89PNG"));
    }
    let mut names: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "cohort.csv",
            "cohort.json",
            "cohort.md",
            "cohort_groups.csv",
            "cohort_strain_exact.png",
            "cohort_strain_paper.png"
        ]
    );
}
