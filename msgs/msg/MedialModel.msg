# The FE model of the open valve: the leaflets' mid-surface, tagged, with its axis.
CaseHeader header
StepOutcome outcome
TriangleMesh mesh        # cell array "thickness" (mm), point array "commissure"
ValveAxis axis
