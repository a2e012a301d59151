# A 3D image or label map.
uint8 ENCODING_GRAY_F32=0      # grayscale, little-endian float32
uint8 ENCODING_LABEL_U16=1     # label map, little-endian uint16 (0 = background)
uint8 ENCODING_BINARY_U8=2     # binary mask, uint8 0/1

CaseHeader header
string role              # open_frame, closed_frame, open_segmentation, direct_segmentation, ...
VolumeGeometry geometry
uint8 encoding
uint8[] data             # voxels, x fastest, then y, then z
