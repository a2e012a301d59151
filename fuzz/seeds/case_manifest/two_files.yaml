case_id: TAV-A
group: adult-trileaflet
modality: tee
open_image: open.nii.gz
closed_image: closed.nii.gz
open_segmentation: seg_open.nii.gz
closed_segmentation: seg_closed.nii.gz
leaflet_labels: {L: 1, R: 2, N: 3}
thickness_mm: 1.2
pressure_mmhg: 75
medial_surface: medial.vtk
patient_name: x
