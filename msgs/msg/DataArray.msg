# A named per-vertex or per-triangle array of a mesh.
string name
uint32 components        # values per element
float64[] values         # element-major
