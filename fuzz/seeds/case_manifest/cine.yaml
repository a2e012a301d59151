case_id: BAV-1
group: adult-bicuspid
modality: ct
image: cine.nii
open_frame: 3
closed_frame: 11
open_segmentation: s.nii
leaflet_labels: {LR: 1, N: 3}
