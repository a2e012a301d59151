# Per-triangle strain of the tracked closed valve relative to the open one.
string mode              # exact (F = F2 F1) or paper (E_FE + E_2D)
float64[] areal          # J - 1
float64[] gl_magnitude   # sqrt(E:E)
float64[] effective      # sqrt(E':E')
