# What the ingest node read of a case besides its images.
CaseHeader header
string case_dir
string out_dir
string group             # adult_tav, adult_bav, ...
string modality          # tee or ct
string[] leaflet_names
uint16[] leaflet_labels
float64 thickness_mm
float64 pressure_mmhg
string parameters_json   # the canonical pipeline parameters of the run
bool has_closed_segmentation  # its manual closed segmentation follows on case/closed_segmentation
bool has_imported_surface     # a mid-surface given with the case follows on case/imported_surface
