# Strain of the tracked valve, per triangle and per leaflet.
CaseHeader header
StepOutcome outcome
StrainField exact
StrainField paper
float64[] reference_areas         # open triangle areas (mm2), the weights of the statistics
LeafletStatistics[] statistics
