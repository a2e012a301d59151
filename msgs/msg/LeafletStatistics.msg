# The strain statistics of one leaflet (or "all") in one mode.
string leaflet
string mode              # exact or paper
Statistic areal
Statistic gl_magnitude
Statistic effective
