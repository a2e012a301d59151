//! The FEM-augmented tracking pipeline (DESIGN §1) as typed steps.
