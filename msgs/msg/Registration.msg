# A registration of a moving image to a fixed one: the pull-back is affine(warp(x)).
AffineTransform affine
DisplacementField warp
DisplacementField inverse_warp
