//! Tests of the FEBio 4.0 export: the file is well-formed XML and carries the mesh, sets,
//! material, loads, boundary conditions, contact and control of the problem exactly.

use nalgebra::{Point3, Vector3};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use vt_mesh::{BoundaryTag, TriMesh};

use crate::febio::{feb_text, leaflet_part_name, leaflet_surface_name, write_feb, FebProblem};
use crate::test_meshes::disc;
use crate::{AnnulusSupport, Compressibility, ContactSettings, DynamicSettings, FeError, Integrator, LeeSacks};
use crate::{VolumetricModel, MMHG_IN_MPA};

/// A parsed XML element (enough of a DOM for the checks).
#[derive(Debug, Default)]
struct Element {
    name: String,
    attributes: Vec<(String, String)>,
    text: String,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attributes.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
    fn all(&self, name: &str) -> std::vec::IntoIter<&Element> {
        self.children.iter().filter(|c| c.name == name).collect::<Vec<_>>().into_iter()
    }
    fn child(&self, name: &str) -> &Element {
        let mut found = self.all(name);
        let first = found.next().unwrap_or_else(|| panic!("<{}> has no <{name}>", self.name));
        assert!(found.next().is_none(), "<{}> has several <{name}>", self.name);
        first
    }
    fn value(&self, name: &str) -> f64 {
        let text = &self.child(name).text;
        text.parse().unwrap_or_else(|_| panic!("<{name}> = {text:?} is not a number"))
    }
    fn numbers(&self) -> Vec<f64> {
        self.text.split(',').map(|s| s.trim().parse().expect("number")).collect()
    }
    fn ids(&self) -> Vec<usize> {
        self.text.split([',', '\n']).filter(|s| !s.trim().is_empty()).map(|s| s.trim().parse().expect("id")).collect()
    }
    fn named(&self, tag: &str, name: &str) -> &Element {
        self.all(tag).find(|c| c.attr("name") == Some(name)).unwrap_or_else(|| panic!("no <{tag} name={name:?}>"))
    }
}

fn element(e: &BytesStart) -> Element {
    let attributes = e
        .attributes()
        .map(|a| {
            let a = a.expect("attribute");
            (String::from_utf8(a.key.as_ref().to_vec()).expect("utf8"), a.unescape_value().expect("value").into_owned())
        })
        .collect();
    Element { name: String::from_utf8(e.name().as_ref().to_vec()).expect("utf8"), attributes, ..Default::default() }
}

/// Parses the whole document (end tags must match: quick-xml checks them) and returns the root.
fn parse(text: &str) -> Element {
    let mut reader = Reader::from_str(text);
    let mut stack = vec![Element::default()];
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) => stack.push(element(&e)),
            Event::Empty(e) => {
                let el = element(&e);
                stack.last_mut().expect("parent").children.push(el);
            }
            Event::End(_) => {
                let mut el = stack.pop().expect("open element");
                el.text = el.text.trim().to_string();
                stack.last_mut().expect("parent").children.push(el);
            }
            Event::Text(t) => stack.last_mut().expect("parent").text.push_str(&t.unescape().expect("text")),
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(stack.len(), 1, "unclosed elements");
    let mut document = stack.pop().expect("document");
    assert_eq!(document.children.len(), 1, "one root element");
    document.children.pop().expect("root")
}

/// Three flat discs (leaflet ids 3, 5, 7) stacked 2 mm apart with their triangles interleaved
/// (t0 of each, t1 of each, ...), rims attached, coordinates with non-round values.
fn three_leaflets() -> TriMesh {
    let base = disc(2, 5.0);
    let (nv, nt) = (base.vertices.len(), base.triangles.len());
    let mut vertices = Vec::new();
    let mut boundary = Vec::new();
    for l in 0..3 {
        let shift = Vector3::new(0.1234567891 * l as f64, -0.3, 2.0 * l as f64 + 1.0 / 3.0);
        vertices.extend(base.vertices.iter().map(|p| Point3::from(p.coords * 1.0137 + shift)));
        boundary.extend(base.boundary.iter().copied());
    }
    let mut triangles = Vec::new();
    let mut leaflet = Vec::new();
    for t in 0..nt {
        for l in 0..3 {
            triangles.push(base.triangles[t].map(|v| v + (l * nv) as u32));
            leaflet.push(3 + 2 * l as u16);
        }
    }
    let mut mesh = TriMesh::new(vertices, triangles, 0).expect("valid mesh");
    mesh.leaflet = leaflet;
    mesh.boundary = boundary;
    mesh
}

/// Deterministic, distinct displacement per vertex.
fn displacement(mesh: &TriMesh) -> Vec<Vector3<f64>> {
    (0..mesh.vertices.len()).map(|v| Vector3::new(0.01 * v as f64, -0.002 * v as f64 + 0.5, (v as f64).sin())).collect()
}

fn dynamics() -> DynamicSettings {
    DynamicSettings {
        end_time: 0.1,
        initial_step: 3e-3,
        max_step: 5e-3,
        integrator: Integrator::GeneralizedAlpha { rho_inf: 0.25 },
        ..Default::default()
    }
}

fn problem<'a>(mesh: &'a TriMesh, d: &'a [Vector3<f64>], dynamics: &'a DynamicSettings) -> FebProblem<'a> {
    FebProblem {
        mesh,
        thickness: 1.2,
        material: LeeSacks::default(),
        pressure: 75.0 * MMHG_IN_MPA,
        ramp_time: 0.05,
        annulus_displacement: d,
        annulus: AnnulusSupport::Hinged,
        contact: Some(ContactSettings::for_thickness(1.2)),
        dynamics,
    }
}

fn export(p: &FebProblem) -> Element {
    let root = parse(&feb_text(p).expect("export"));
    assert_eq!(root.name, "febio_spec");
    assert_eq!(root.attr("version"), Some("4.0"));
    root
}

#[test]
fn nodes_elements_sets_and_surfaces_match_the_mesh() {
    let (mesh, dynamics) = (three_leaflets(), dynamics());
    let d = displacement(&mesh);
    let root = export(&problem(&mesh, &d, &dynamics));
    let xml_mesh = root.child("Mesh");
    let nodes: Vec<&Element> = xml_mesh.child("Nodes").all("node").collect();
    assert_eq!(nodes.len(), mesh.vertices.len());
    for (v, node) in nodes.iter().enumerate() {
        assert_eq!(node.attr("id"), Some((v + 1).to_string().as_str()));
        let x = node.numbers();
        assert!((Vector3::new(x[0], x[1], x[2]) - mesh.vertices[v].coords).amax() <= 1e-9, "node {v}");
    }
    let parts: Vec<&Element> = xml_mesh.all("Elements").collect();
    assert_eq!(parts.len(), 3);
    let mut element_ids = Vec::new();
    for id in [3u16, 5, 7] {
        let expected: Vec<Vec<f64>> = (0..mesh.triangles.len())
            .filter(|&t| mesh.leaflet[t] == id)
            .map(|t| mesh.triangles[t].iter().map(|&v| (v + 1) as f64).collect())
            .collect();
        let part = xml_mesh.named("Elements", &leaflet_part_name(id));
        assert_eq!(part.attr("type"), Some("tri3"));
        let elems: Vec<Vec<f64>> = part.all("elem").map(|e| e.numbers()).collect();
        assert_eq!(elems, expected, "leaflet {id} element set");
        element_ids.extend(part.all("elem").map(|e| e.attr("id").expect("id").parse::<usize>().expect("id")));
        let facets: Vec<Vec<f64>> =
            xml_mesh.named("Surface", &leaflet_surface_name(id)).all("tri3").map(|e| e.numbers()).collect();
        assert_eq!(facets, expected, "leaflet {id} surface keeps the winding");
        let domain = root.child("MeshDomains").named("ShellDomain", &leaflet_part_name(id));
        assert_eq!(domain.attr("mat"), Some("leaflet"));
        assert_eq!(domain.value("shell_thickness"), 1.2);
    }
    element_ids.sort_unstable();
    assert_eq!(element_ids, (1..=mesh.triangles.len()).collect::<Vec<_>>());
    let attached: Vec<usize> =
        (0..mesh.vertices.len()).filter(|&v| mesh.boundary[v] == BoundaryTag::Attached).map(|v| v + 1).collect();
    assert_eq!(attached.len(), 3 * 12);
    assert_eq!(xml_mesh.named("NodeSet", "annulus").ids(), attached);
}

#[test]
fn material_parameters_appear_with_their_values() {
    let (mesh, dynamics) = (three_leaflets(), dynamics());
    let d = displacement(&mesh);
    let mut p = problem(&mesh, &d, &dynamics);
    let root = export(&p);
    let material = root.child("Material").child("material");
    assert_eq!(material.attr("type"), Some("uncoupled isotropic Lee-Sacks"));
    assert_eq!(material.value("c0"), 0.067);
    assert_eq!(material.value("c1"), 0.013);
    assert_eq!(material.value("c2"), 35.0);
    assert_eq!(material.value("k"), 5.0);
    assert_eq!(material.value("tangent_scale"), 1.0);
    assert_eq!(material.value("density"), 1.1e-9);
    assert_eq!(material.child("pressure_model").text, "default");
    p.material = LeeSacks {
        c0: 0.0676,
        tangent_scale: 20.0,
        compressibility: Compressibility::Compressible { bulk_modulus: 7.5, volumetric: VolumetricModel::Quadratic },
        ..LeeSacks::default()
    };
    let root = export(&p);
    let m = root.child("Material").child("material");
    assert_eq!((m.value("c0"), m.value("tangent_scale"), m.value("k")), (0.0676, 20.0, 7.5));
    assert_eq!(m.child("pressure_model").text, "Abaqus");
}

/// Linear interpolation of a load controller's points at time t (constant extension).
fn curve_at(root: &Element, id: &str, t: f64) -> f64 {
    let lc = root.child("LoadData").all("load_controller").find(|c| c.attr("id") == Some(id)).expect("curve");
    assert_eq!(lc.attr("type"), Some("loadcurve"));
    assert_eq!(lc.child("interpolate").text, "LINEAR");
    let pts: Vec<Vec<f64>> = lc.child("points").all("pt").map(|p| p.numbers()).collect();
    if t <= pts[0][0] {
        return pts[0][1];
    }
    for w in pts.windows(2) {
        if t <= w[1][0] {
            return w[0][1] + (w[1][1] - w[0][1]) * (t - w[0][0]) / (w[1][0] - w[0][0]);
        }
    }
    pts[pts.len() - 1][1]
}

#[test]
fn pressure_ramps_to_its_value_at_the_ramp_time_on_every_leaflet() {
    let (mesh, dynamics) = (three_leaflets(), dynamics());
    let d = displacement(&mesh);
    let root = export(&problem(&mesh, &d, &dynamics));
    let loads: Vec<&Element> = root.child("Loads").all("surface_load").collect();
    assert_eq!(loads.len(), 3);
    let p = 75.0 * MMHG_IN_MPA;
    for (load, id) in loads.iter().zip([3u16, 5, 7]) {
        assert_eq!(load.attr("type"), Some("pressure"));
        assert_eq!(load.attr("surface"), Some(leaflet_surface_name(id).as_str()));
        assert_eq!(load.child("shell_bottom").text, "0");
        let value = load.child("pressure");
        let lc = value.attr("lc").expect("pressure load curve");
        let magnitude: f64 = value.text.parse().expect("pressure");
        assert!((magnitude * curve_at(&root, lc, 0.05) - p).abs() <= 1e-15);
        assert!((magnitude * curve_at(&root, lc, 0.025) - 0.5 * p).abs() <= 1e-15);
        assert_eq!(magnitude * curve_at(&root, lc, 0.0), 0.0);
        assert!((magnitude * curve_at(&root, lc, 0.1) - p).abs() <= 1e-15);
    }
}

#[test]
fn prescribed_displacement_of_every_attached_node_matches_the_input() {
    let (mesh, dynamics) = (three_leaflets(), dynamics());
    let d = displacement(&mesh);
    for support in [AnnulusSupport::Hinged, AnnulusSupport::Clamped] {
        let root = export(&FebProblem { annulus: support, ..problem(&mesh, &d, &dynamics) });
        let set = root.child("Mesh").named("NodeSet", "annulus").ids();
        let bcs: Vec<&Element> = root.child("Boundary").all("bc").collect();
        assert_eq!(bcs.len(), if support == AnnulusSupport::Clamped { 6 } else { 3 });
        for bc in bcs {
            assert_eq!(bc.attr("node_set"), Some("annulus"));
            let dof = bc.child("dof").text.clone();
            let kind = if dof.starts_with('s') { "prescribed shell displacement" } else { "prescribed displacement" };
            assert_eq!(bc.attr("type"), Some(kind));
            let c = ["x", "y", "z"].iter().position(|n| dof.ends_with(n)).expect("component");
            let value = bc.child("value");
            assert_eq!(value.attr("type"), Some("map"));
            let lc = value.attr("lc").expect("load curve");
            assert_eq!(curve_at(&root, lc, 0.05), 1.0);
            assert_eq!(curve_at(&root, lc, 0.0125), 0.25);
            let map = root.child("MeshData").named("NodeData", &value.text);
            assert_eq!(map.attr("node_set"), Some("annulus"));
            let entries: Vec<&Element> = map.all("node").collect();
            assert_eq!(entries.len(), set.len());
            for entry in entries {
                let lid: usize = entry.attr("lid").expect("lid").parse().expect("lid");
                let vertex = set[lid - 1] - 1;
                let given: f64 = entry.text.parse().expect("value");
                assert_eq!(given, d[vertex][c], "vertex {vertex}, component {c}");
            }
        }
    }
}

#[test]
fn control_contact_and_output_follow_the_settings() {
    let (mesh, dynamics) = (three_leaflets(), dynamics());
    let d = displacement(&mesh);
    let root = export(&problem(&mesh, &d, &dynamics));
    let control = root.child("Control");
    assert_eq!(control.child("analysis").text, "DYNAMIC");
    let steps = control.value("time_steps");
    assert_eq!(steps, 34.0);
    assert!((steps * control.value("step_size") - 0.1).abs() <= 1e-15);
    assert_eq!(control.child("time_stepper").value("dtmax"), 5e-3);
    let solver = control.child("solver");
    assert_eq!((solver.value("dtol"), solver.value("etol"), solver.value("rtol")), (1e-3, 1e-2, 0.0));
    assert_eq!(solver.value("rhoi"), 0.25);
    let contacts: Vec<&Element> = root.child("Contact").all("contact").collect();
    let pairs: Vec<&str> = contacts.iter().map(|c| c.attr("surface_pair").expect("pair")).collect();
    assert_eq!(pairs, ["contact_3_5", "contact_3_7", "contact_5_7"]);
    for c in &contacts {
        assert_eq!(c.attr("type"), Some("sliding-elastic"));
        assert_eq!(c.value("penalty"), 1.0);
        assert_eq!(c.value("shell_bottom_primary"), 1.0);
    }
    let pair = root.child("Mesh").named("SurfacePair", "contact_5_7");
    assert_eq!(pair.child("primary").text, leaflet_surface_name(5));
    assert_eq!(pair.child("secondary").text, leaflet_surface_name(7));
    let vars: Vec<&str> = root.child("Output").child("plotfile").all("var").filter_map(|v| v.attr("type")).collect();
    assert!(vars.contains(&"Lagrange strain") && vars.contains(&"contact pressure"));

    let newmark = DynamicSettings { integrator: Integrator::Newmark, ..dynamics };
    let root = export(&FebProblem { contact: None, ..problem(&mesh, &d, &newmark) });
    assert!(root.all("Contact").next().is_none() && root.child("Mesh").all("SurfacePair").next().is_none());
    let solver = root.child("Control").child("solver");
    assert_eq!((solver.value("rhoi"), solver.value("beta"), solver.value("gamma")), (-2.0, 0.25, 0.5));
}

fn settings_error(result: Result<String, FeError>) -> String {
    match result {
        Err(e @ (FeError::Settings(_) | FeError::Mesh(_) | FeError::MaterialParameters(_))) => e.to_string(),
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn bad_input_gives_a_clear_error() {
    let (mut mesh, dynamics) = (three_leaflets(), dynamics());
    let mut d = displacement(&mesh);
    let base = problem(&mesh, &d, &dynamics);
    let nan = f64::NAN;
    assert!(settings_error(feb_text(&FebProblem { pressure: nan, ..base })).contains("pressure"));
    assert!(settings_error(feb_text(&FebProblem { thickness: f64::INFINITY, ..base })).contains("thickness"));
    assert!(settings_error(feb_text(&FebProblem { ramp_time: 0.2, ..base })).contains("ramp time"));
    let bad_material = LeeSacks { c1: nan, ..LeeSacks::default() };
    assert!(settings_error(feb_text(&FebProblem { material: bad_material, ..base })).contains("c1"));
    let incompressible = FebProblem { material: LeeSacks::incompressible(), ..base };
    assert!(settings_error(feb_text(&incompressible)).contains("incompressible"));
    let rho = DynamicSettings { integrator: Integrator::GeneralizedAlpha { rho_inf: 1.5 }, ..dynamics };
    assert!(settings_error(feb_text(&problem(&mesh, &d, &rho))).contains("rho_inf"));
    let short = &d[..5];
    assert!(settings_error(feb_text(&FebProblem { annulus_displacement: short, ..base })).contains("5 entries"));
    let offset = ContactSettings { offset: 1.0, ..ContactSettings::for_thickness(1.2) };
    assert!(settings_error(feb_text(&FebProblem { contact: Some(offset), ..base })).contains("offset"));

    let attached = mesh.boundary.iter().position(|&b| b == BoundaryTag::Attached).expect("attached vertex");
    d[attached].y = nan;
    let message = settings_error(feb_text(&problem(&mesh, &d, &dynamics)));
    assert!(message.contains(&format!("vertex {attached}")), "{message}");
    d[attached].y = 0.0;
    mesh.vertices[4].z = f64::INFINITY;
    assert!(settings_error(feb_text(&problem(&mesh, &d, &dynamics))).contains("vertex 4"));
    mesh.vertices[4].z = 0.0;
    mesh.boundary.fill(BoundaryTag::Interior);
    assert!(settings_error(feb_text(&problem(&mesh, &d, &dynamics))).contains("attached"));
}

#[test]
fn the_file_is_written_atomically_and_errors_name_the_path() {
    let (mesh, dynamics) = (three_leaflets(), dynamics());
    let d = displacement(&mesh);
    let p = problem(&mesh, &d, &dynamics);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("model.feb");
    write_feb(&path, &p).expect("write");
    assert_eq!(std::fs::read_to_string(&path).expect("read"), feb_text(&p).expect("text"));
    let entries = std::fs::read_dir(dir.path()).expect("dir").count();
    assert_eq!(entries, 1, "no temporary file left behind");
    let missing = dir.path().join("no_such_dir").join("model.feb");
    let message = write_feb(&missing, &p).expect_err("missing directory").to_string();
    assert!(message.contains("no_such_dir"), "{message}");
}
