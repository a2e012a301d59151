# A triangulated leaflet surface (all leaflets of a valve in one mesh).
uint8 BOUNDARY_INTERIOR=0
uint8 BOUNDARY_ATTACHED=1      # on the hinge line to the aortic root (prescribed motion)
uint8 BOUNDARY_FREE_EDGE=2

CaseHeader header
string role              # open_medial, fe_frame, tracked_closed, ...
float64[] vertices       # x, y, z per vertex (mm, RAS)
uint32[] triangles       # three vertex indices per triangle
uint16[] leaflet         # per triangle: the leaflet's segmentation label
uint8[] boundary         # per vertex: a BOUNDARY_ value
DataArray[] point_data
DataArray[] cell_data
