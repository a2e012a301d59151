# Step 1: the open frame registered to the closed one, and the open segmentation through it.
CaseHeader header
StepOutcome outcome
Registration registration
Volume segmentation      # the direct closed segmentation (uint16 labels, closed grid)
