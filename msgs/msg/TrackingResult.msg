# The FE prior, the registration phi3 and the tracked closed valve (DESIGN section 1, steps 5-9).
CaseHeader header
StepOutcome outcome
Registration[] prior_steps          # phi1 ... phi(N-1) of the binary frames (registration prior)
Volume[] prior_binaries             # the binary frames (registration prior)
DisplacementField[] prior_extension # one field (extension prior), else empty
Volume synthetic                    # the open frame through the prior, on the closed grid
Registration phi3                   # closed (fixed) -> synthetic (moving)
Volume proposed                     # the proposed closed segmentation
TriangleMesh tracked                # the tracked closed mid-surface (open vertex order)
