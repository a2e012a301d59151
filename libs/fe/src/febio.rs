//! The FEBio bridge: the closure problem of `valvetrack simulate` as an FEBio 4.0 input file
//! (`<febio_spec version="4.0">`) that a user can open in FEBio Studio or run with `febio4`.
//!
//! What is written (FE_NOTES §1): `tri3` shells (one `Elements` part, i.e. element set, one
//! `ShellDomain` and one `Surface` per leaflet id, same vertex order and winding as the mesh),
//! uniform `shell_thickness`, the `uncoupled isotropic Lee-Sacks` material (`c0`, `c1`, `c2`,
//! `tangent_scale`, bulk modulus `k`, `pressure_model` default = ½k ln²J or Abaqus = ½k(J−1)²,
//! `density`), a follower `pressure` surface load on every leaflet surface ramped by load curve 1,
//! the attached (annulus) vertices in the node set `annulus` with a `prescribed displacement` per
//! component whose per-node values (node data maps `annulus_dx/dy/dz`) are reached at the end of
//! the ramp (load curve 2), optional `sliding-elastic` penalty contact between every pair of
//! leaflets, a DYNAMIC analysis with the automatic time stepper and generalised-α (`rhoi` = ρ∞)
//! or trapezoidal Newmark (`rhoi` = −2), and a plot file request.
//!
//! Conventions that differ from our solver, so results are comparable but not identical:
//! * FEBio's `tri3` shell is a solid-like shell whose nodes lie on its *front* face, the body
//!   extending one thickness along −N (N = (x2 − x1) × (x3 − x1), toward the ventricular side
//!   here). The mesh vertices are written unchanged, so FEBio's mid-surface lies h/2 on the
//!   ventricular side of ours.
//! * Pressure: FEBio's traction is −p n on a facet with normal n from its node order; the facets
//!   keep the mesh winding (n toward the aortic side), so a positive p pushes from the aortic
//!   side exactly like [`crate::pressure`].
//! * Hinged annulus: only the nodal displacement is prescribed (the shell director is free);
//!   clamped: the back-face (`shell displacement`) DOFs get the same motion, which keeps the
//!   director.
//! * Contact acts between the shells' back (ventricular) faces, the faces that meet at
//!   coaptation; with FEBio's physical thickness that keeps the mid-surfaces one thickness
//!   apart (our offset ξ = h). Our penalty κ [MPa/mm] is FEBio's `penalty` (pressure per unit
//!   penetration); FEBio has no activation band and no contact within one leaflet.
//! * Convergence: FEBio's `dtol`, `etol` are ours; `rtol` is 0 (FEBio's default: our residual
//!   criterion with a round-off floor has no FEBio counterpart); full Newton (`max_ups` 0).
//!
//! Unverified: FEBio is not installed here. The file follows the 4.0 format as read from
//! FEBio's source (FEBioXML readers, the ADD_PARAMETER names of the classes used) and the
//! TestSuite's `Verify/*.feb` files; it has not been run through FEBio.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Vector3;
use vt_mesh::{BoundaryTag, TriMesh};

use crate::contact::ContactSettings;
use crate::dynamics::{DynamicSettings, Integrator};
use crate::material::{Compressibility, LeeSacks, VolumetricModel};
use crate::model::AnnulusSupport;
use crate::FeError;

/// The closure problem to export; borrows what `valvetrack simulate` solves.
#[derive(Debug, Clone, Copy)]
pub struct FebProblem<'a> {
    /// Tagged leaflet mesh (mm): per-triangle leaflet ids, per-vertex boundary tags.
    pub mesh: &'a TriMesh,
    /// Uniform shell thickness h [mm].
    pub thickness: f64,
    pub material: LeeSacks,
    /// Uniform follower pressure on the aortic side at the end of the ramp [MPa].
    pub pressure: f64,
    /// Time over which pressure and annulus motion are ramped in linearly [s].
    pub ramp_time: f64,
    /// Displacement of every vertex at the end of the ramp [mm] (one per mesh vertex; only the
    /// attached vertices' entries are used). All zero for a fixed annulus.
    pub annulus_displacement: &'a [Vector3<f64>],
    pub annulus: AnnulusSupport,
    /// Leaflet–leaflet contact; `None` turns it off.
    pub contact: Option<ContactSettings>,
    /// Density, end time, steps, integrator and tolerances of the dynamic run.
    pub dynamics: &'a DynamicSettings,
}

/// Writes `problem` as an FEBio 4.0 input file at `path` (atomically).
pub fn write_feb(path: &Path, problem: &FebProblem) -> Result<(), FeError> {
    let text = feb_text(problem)?;
    vt_atomic_file::write_bytes(path, text.as_bytes())
        .map_err(|e| FeError::Mesh(format!("writing the FEBio file {}: {e}", path.display())))
}

/// The FEBio 4.0 input file of `problem` as text.
pub fn feb_text(problem: &FebProblem) -> Result<String, FeError> {
    validate(problem)?;
    let leaflets = leaflet_groups(problem.mesh);
    let attached: Vec<usize> =
        (0..problem.mesh.vertices.len()).filter(|&v| problem.mesh.boundary[v] == BoundaryTag::Attached).collect();
    let mut out = String::with_capacity(128 * (problem.mesh.vertices.len() + 2 * problem.mesh.triangles.len()));
    out.push_str("<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n");
    out.push_str("<!-- valvetrack closure model: tri3 Lee-Sacks shells, units mm, N, MPa, tonne/mm^3, s -->\n");
    out.push_str("<febio_spec version=\"4.0\">\n\t<Module type=\"solid\"/>\n");
    write_control(&mut out, problem.dynamics);
    write_material(&mut out, &problem.material, problem.dynamics.density)?;
    write_mesh(&mut out, problem, &leaflets, &attached);
    write_domains(&mut out, &leaflets, problem.thickness);
    write_node_data(&mut out, problem, &attached);
    write_boundary(&mut out, problem.annulus);
    write_loads(&mut out, &leaflets, problem.pressure);
    if let Some(contact) = &problem.contact {
        write_contact(&mut out, &leaflets, contact);
    }
    write_load_curves(&mut out, problem.ramp_time, problem.dynamics.end_time);
    write_output(&mut out, problem.contact.is_some());
    out.push_str("</febio_spec>\n");
    Ok(out)
}

/// Name of the element part / shell domain of a leaflet id.
pub fn leaflet_part_name(leaflet: u16) -> String {
    format!("leaflet_{leaflet}")
}

/// Name of the surface of a leaflet id.
pub fn leaflet_surface_name(leaflet: u16) -> String {
    format!("leaflet_{leaflet}_surface")
}

/// Triangles of each leaflet id (ascending ids, mesh order within a leaflet).
fn leaflet_groups(mesh: &TriMesh) -> BTreeMap<u16, Vec<usize>> {
    let mut groups: BTreeMap<u16, Vec<usize>> = BTreeMap::new();
    for (t, &id) in mesh.leaflet.iter().enumerate() {
        groups.entry(id).or_default().push(t);
    }
    groups
}

fn finite_positive(name: &str, value: f64) -> Result<(), FeError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FeError::Settings(format!("FEBio export: {name} must be a finite value > 0, got {value}")))
    }
}

fn validate(problem: &FebProblem) -> Result<(), FeError> {
    let mesh = problem.mesh;
    mesh.validate().map_err(|e| FeError::Mesh(format!("FEBio export: {e}")))?;
    if mesh.triangles.is_empty() {
        return Err(FeError::Mesh("FEBio export: the mesh has no triangles".into()));
    }
    if let Some(v) = mesh.vertices.iter().position(|p| !p.coords.iter().all(|c| c.is_finite())) {
        return Err(FeError::Mesh(format!(
            "FEBio export: vertex {v} has a non-finite coordinate {:?}",
            mesh.vertices[v]
        )));
    }
    if !mesh.boundary.contains(&BoundaryTag::Attached) {
        return Err(FeError::Mesh(
            "FEBio export: no vertex is tagged attached (boundary = 1): the prescribed annulus is undefined".into(),
        ));
    }
    if problem.annulus_displacement.len() != mesh.vertices.len() {
        return Err(FeError::Settings(format!(
            "FEBio export: annulus_displacement has {} entries, the mesh has {} vertices",
            problem.annulus_displacement.len(),
            mesh.vertices.len()
        )));
    }
    let bad_displacement = (0..mesh.vertices.len()).find(|&v| {
        mesh.boundary[v] == BoundaryTag::Attached && !problem.annulus_displacement[v].iter().all(|c| c.is_finite())
    });
    if let Some(v) = bad_displacement {
        return Err(FeError::Settings(format!(
            "FEBio export: annulus displacement of attached vertex {v} is not finite: {:?}",
            problem.annulus_displacement[v]
        )));
    }
    finite_positive("thickness [mm]", problem.thickness)?;
    problem.material.validate()?;
    if problem.material.compressibility == Compressibility::Incompressible {
        return Err(FeError::Settings(
            "FEBio export: FEBio's uncoupled Lee-Sacks material needs a bulk modulus k; the incompressible limit has \
             no equivalent (use Compressibility::Compressible)"
                .into(),
        ));
    }
    if !(problem.pressure.is_finite() && problem.pressure >= 0.0) {
        return Err(FeError::Settings(format!(
            "FEBio export: pressure must be finite and >= 0 MPa, got {}",
            problem.pressure
        )));
    }
    finite_positive("ramp time [s]", problem.ramp_time)?;
    validate_dynamics(problem.dynamics, problem.ramp_time)?;
    if let Some(contact) = &problem.contact {
        contact.validate()?;
        if (contact.offset - problem.thickness).abs() > 1e-12 * problem.thickness {
            return Err(FeError::Settings(format!(
                "FEBio export: contact offset {} mm differs from the thickness {} mm; FEBio's shell back-face contact \
                 keeps the mid-surfaces exactly one thickness apart",
                contact.offset, problem.thickness
            )));
        }
    }
    Ok(())
}

fn validate_dynamics(d: &DynamicSettings, ramp_time: f64) -> Result<(), FeError> {
    finite_positive("density [tonne/mm^3]", d.density)?;
    finite_positive("end time [s]", d.end_time)?;
    finite_positive("initial time step [s]", d.initial_step)?;
    finite_positive("minimum time step [s]", d.min_step)?;
    finite_positive("maximum time step [s]", d.max_step)?;
    finite_positive("displacement tolerance", d.displacement_tolerance)?;
    finite_positive("energy tolerance", d.energy_tolerance)?;
    finite_positive("line-search tolerance", d.line_search_tolerance)?;
    if ramp_time > d.end_time {
        return Err(FeError::Settings(format!(
            "FEBio export: ramp time {ramp_time} s is longer than the end time {} s",
            d.end_time
        )));
    }
    if d.initial_step > d.end_time || d.min_step > d.max_step {
        return Err(FeError::Settings(format!(
            "FEBio export: time steps must satisfy min <= max and initial <= end time, got min {}, max {}, initial \
             {}, end {}",
            d.min_step, d.max_step, d.initial_step, d.end_time
        )));
    }
    if let Integrator::GeneralizedAlpha { rho_inf } = d.integrator {
        if !(0.0..=1.0).contains(&rho_inf) {
            return Err(FeError::Settings(format!(
                "FEBio export: generalised-alpha rho_inf must be in [0, 1], got {rho_inf}"
            )));
        }
    }
    Ok(())
}

/// Shortest text that parses back to the same f64 (exponent form for very small or large values).
fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 {
        "0".into()
    } else if (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn tag(out: &mut String, indent: usize, name: &str, value: &str) {
    tag_with(out, indent, name, "", value);
}

/// `<name attributes>value</name>`; `attributes` starts with a space when not empty.
fn tag_with(out: &mut String, indent: usize, name: &str, attributes: &str, value: &str) {
    let _ = writeln!(out, "{}<{name}{attributes}>{value}</{name}>", "\t".repeat(indent));
}

/// Number of steps and step size with steps × size = end time exactly (FEBio ends at their product).
fn time_steps(d: &DynamicSettings) -> (usize, f64) {
    let steps = (d.end_time / d.initial_step - 1e-9).ceil().max(1.0) as usize;
    (steps, d.end_time / steps as f64)
}

fn write_control(out: &mut String, d: &DynamicSettings) {
    let (steps, size) = time_steps(d);
    out.push_str("\t<Control>\n");
    tag(out, 2, "analysis", "DYNAMIC");
    tag(out, 2, "time_steps", &steps.to_string());
    tag(out, 2, "step_size", &num(size));
    tag(out, 2, "plot_zero_state", "1");
    tag(out, 2, "plot_level", "PLOT_MAJOR_ITRS");
    tag(out, 2, "output_level", "OUTPUT_MAJOR_ITRS");
    out.push_str("\t\t<time_stepper type=\"default\">\n");
    tag(out, 3, "max_retries", &d.max_retries.to_string());
    tag(out, 3, "opt_iter", &d.optimal_iterations.to_string());
    tag(out, 3, "dtmin", &num(d.min_step));
    tag(out, 3, "dtmax", &num(d.max_step));
    tag(out, 3, "cutback", "0.5");
    out.push_str("\t\t</time_stepper>\n");
    out.push_str("\t\t<solver type=\"solid\">\n");
    tag(out, 3, "symmetric_stiffness", "symmetric");
    tag(out, 3, "dtol", &num(d.displacement_tolerance));
    tag(out, 3, "etol", &num(d.energy_tolerance));
    tag(out, 3, "rtol", "0");
    tag(out, 3, "lstol", &num(d.line_search_tolerance));
    tag(out, 3, "max_refs", &d.max_iterations.to_string());
    match d.integrator {
        Integrator::GeneralizedAlpha { rho_inf } => tag(out, 3, "rhoi", &num(rho_inf)),
        Integrator::Newmark => {
            tag(out, 3, "rhoi", "-2");
            tag(out, 3, "alpha", "1");
            tag(out, 3, "beta", "0.25");
            tag(out, 3, "gamma", "0.5");
        }
    }
    out.push_str("\t\t\t<qn_method type=\"BFGS\">\n");
    tag(out, 4, "max_ups", "0");
    out.push_str("\t\t\t</qn_method>\n\t\t</solver>\n\t</Control>\n");
}

fn write_material(out: &mut String, m: &LeeSacks, density: f64) -> Result<(), FeError> {
    let (k, model) = match m.compressibility {
        Compressibility::Compressible { bulk_modulus, volumetric: VolumetricModel::LogSquared } => {
            (bulk_modulus, "default")
        }
        Compressibility::Compressible { bulk_modulus, volumetric: VolumetricModel::Quadratic } => {
            (bulk_modulus, "Abaqus")
        }
        Compressibility::Incompressible => {
            return Err(FeError::Settings("FEBio export: the incompressible limit has no FEBio equivalent".into()))
        }
    };
    out.push_str("\t<Material>\n");
    out.push_str("\t\t<material id=\"1\" name=\"leaflet\" type=\"uncoupled isotropic Lee-Sacks\">\n");
    tag(out, 3, "density", &num(density));
    tag(out, 3, "k", &num(k));
    tag(out, 3, "pressure_model", model);
    tag(out, 3, "c0", &num(m.c0));
    tag(out, 3, "c1", &num(m.c1));
    tag(out, 3, "c2", &num(m.c2));
    tag(out, 3, "tangent_scale", &num(m.tangent_scale));
    out.push_str("\t\t</material>\n\t</Material>\n");
    Ok(())
}

/// Comma-separated 1-based ids, 16 per line.
fn id_list(out: &mut String, ids: &[usize]) {
    for chunk in ids.chunks(16) {
        let line: Vec<String> = chunk.iter().map(|i| (i + 1).to_string()).collect();
        let _ = writeln!(out, "\t\t\t{}", line.join(","));
    }
}

fn write_mesh(out: &mut String, problem: &FebProblem, leaflets: &BTreeMap<u16, Vec<usize>>, attached: &[usize]) {
    let mesh = problem.mesh;
    out.push_str("\t<Mesh>\n\t\t<Nodes name=\"leaflets\">\n");
    for (v, p) in mesh.vertices.iter().enumerate() {
        let _ = writeln!(out, "\t\t\t<node id=\"{}\">{},{},{}</node>", v + 1, num(p.x), num(p.y), num(p.z));
    }
    out.push_str("\t\t</Nodes>\n");
    let connectivity = |t: usize| mesh.triangles[t].map(|v| (v + 1).to_string()).join(",");
    let mut element_id = 0usize;
    for (&id, tris) in leaflets {
        let _ = writeln!(out, "\t\t<Elements type=\"tri3\" name=\"{}\">", leaflet_part_name(id));
        for &t in tris {
            element_id += 1;
            let _ = writeln!(out, "\t\t\t<elem id=\"{element_id}\">{}</elem>", connectivity(t));
        }
        out.push_str("\t\t</Elements>\n");
    }
    out.push_str("\t\t<NodeSet name=\"annulus\">\n");
    id_list(out, attached);
    out.push_str("\t\t</NodeSet>\n");
    for (&id, tris) in leaflets {
        let _ = writeln!(out, "\t\t<Surface name=\"{}\">", leaflet_surface_name(id));
        for (k, &t) in tris.iter().enumerate() {
            let _ = writeln!(out, "\t\t\t<tri3 id=\"{}\">{}</tri3>", k + 1, connectivity(t));
        }
        out.push_str("\t\t</Surface>\n");
    }
    if problem.contact.is_some() {
        for (a, b) in leaflet_pairs(leaflets) {
            let _ = writeln!(out, "\t\t<SurfacePair name=\"contact_{a}_{b}\">");
            tag(out, 3, "primary", &leaflet_surface_name(a));
            tag(out, 3, "secondary", &leaflet_surface_name(b));
            out.push_str("\t\t</SurfacePair>\n");
        }
    }
    out.push_str("\t</Mesh>\n");
}

fn leaflet_pairs(leaflets: &BTreeMap<u16, Vec<usize>>) -> Vec<(u16, u16)> {
    let ids: Vec<u16> = leaflets.keys().copied().collect();
    let mut pairs = Vec::new();
    for (i, &a) in ids.iter().enumerate() {
        for &b in &ids[i + 1..] {
            pairs.push((a, b));
        }
    }
    pairs
}

fn write_domains(out: &mut String, leaflets: &BTreeMap<u16, Vec<usize>>, thickness: f64) {
    out.push_str("\t<MeshDomains>\n");
    for &id in leaflets.keys() {
        let _ = writeln!(out, "\t\t<ShellDomain name=\"{}\" mat=\"leaflet\">", leaflet_part_name(id));
        tag(out, 3, "shell_thickness", &num(thickness));
        out.push_str("\t\t</ShellDomain>\n");
    }
    out.push_str("\t</MeshDomains>\n");
}

const COMPONENTS: [&str; 3] = ["x", "y", "z"];

fn write_node_data(out: &mut String, problem: &FebProblem, attached: &[usize]) {
    out.push_str("\t<MeshData>\n");
    for (c, name) in COMPONENTS.iter().enumerate() {
        let _ = writeln!(out, "\t\t<NodeData name=\"annulus_d{name}\" node_set=\"annulus\" data_type=\"scalar\">");
        for (k, &v) in attached.iter().enumerate() {
            let _ = writeln!(out, "\t\t\t<node lid=\"{}\">{}</node>", k + 1, num(problem.annulus_displacement[v][c]));
        }
        out.push_str("\t\t</NodeData>\n");
    }
    out.push_str("\t</MeshData>\n");
}

fn write_boundary(out: &mut String, support: AnnulusSupport) {
    out.push_str("\t<Boundary>\n");
    let mut prescribed = |kind: &str, dof_prefix: &str| {
        for name in COMPONENTS {
            let _ = writeln!(
                out,
                "\t\t<bc name=\"annulus_{dof_prefix}{name}\" node_set=\"annulus\" type=\"prescribed {kind}\">"
            );
            tag(out, 3, "dof", &format!("{dof_prefix}{name}"));
            tag_with(out, 3, "value", " lc=\"2\" type=\"map\"", &format!("annulus_d{name}"));
            tag(out, 3, "relative", "0");
            out.push_str("\t\t</bc>\n");
        }
    };
    prescribed("displacement", "");
    if support == AnnulusSupport::Clamped {
        prescribed("shell displacement", "s");
    }
    out.push_str("\t</Boundary>\n");
}

fn write_loads(out: &mut String, leaflets: &BTreeMap<u16, Vec<usize>>, pressure: f64) {
    out.push_str("\t<Loads>\n");
    for &id in leaflets.keys() {
        let _ = writeln!(
            out,
            "\t\t<surface_load name=\"pressure_{id}\" surface=\"{}\" type=\"pressure\">",
            leaflet_surface_name(id)
        );
        tag_with(out, 3, "pressure", " lc=\"1\"", &num(pressure));
        tag(out, 3, "symmetric_stiffness", "1");
        tag(out, 3, "linear", "0");
        tag(out, 3, "shell_bottom", "0");
        out.push_str("\t\t</surface_load>\n");
    }
    out.push_str("\t</Loads>\n");
}

fn write_contact(out: &mut String, leaflets: &BTreeMap<u16, Vec<usize>>, contact: &ContactSettings) {
    out.push_str("\t<Contact>\n");
    for (a, b) in leaflet_pairs(leaflets) {
        let _ = writeln!(
            out,
            "\t\t<contact name=\"contact_{a}_{b}\" surface_pair=\"contact_{a}_{b}\" type=\"sliding-elastic\">"
        );
        tag(out, 3, "laugon", "PENALTY");
        tag(out, 3, "penalty", &num(contact.stiffness));
        tag(out, 3, "auto_penalty", "0");
        tag(out, 3, "two_pass", "1");
        tag(out, 3, "symmetric_stiffness", "1");
        tag(out, 3, "search_tol", "0.01");
        tag(out, 3, "shell_bottom_primary", "1");
        tag(out, 3, "shell_bottom_secondary", "1");
        tag(out, 3, "offset", "0");
        out.push_str("\t\t</contact>\n");
    }
    out.push_str("\t</Contact>\n");
}

fn write_load_curves(out: &mut String, ramp: f64, end: f64) {
    out.push_str("\t<LoadData>\n");
    for (id, name) in [(1, "pressure_ramp"), (2, "annulus_ramp")] {
        let _ = writeln!(out, "\t\t<load_controller id=\"{id}\" name=\"{name}\" type=\"loadcurve\">");
        tag(out, 3, "interpolate", "LINEAR");
        tag(out, 3, "extend", "CONSTANT");
        out.push_str("\t\t\t<points>\n");
        tag(out, 4, "pt", "0,0");
        tag(out, 4, "pt", &format!("{},1", num(ramp)));
        if end > ramp {
            tag(out, 4, "pt", &format!("{},1", num(end)));
        }
        out.push_str("\t\t\t</points>\n\t\t</load_controller>\n");
    }
    out.push_str("\t</LoadData>\n");
}

fn write_output(out: &mut String, contact: bool) {
    out.push_str("\t<Output>\n\t\t<plotfile type=\"febio\">\n");
    let mut vars = vec!["displacement", "stress", "Lagrange strain", "shell director", "relative volume"];
    if contact {
        vars.extend(["contact pressure", "contact gap"]);
    }
    for v in vars {
        let _ = writeln!(out, "\t\t\t<var type=\"{v}\"/>");
    }
    out.push_str("\t\t</plotfile>\n\t</Output>\n");
}
