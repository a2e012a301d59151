# Area-weighted summary of one strain measure.
float64 mean
float64 min
float64 max
