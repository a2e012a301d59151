# The valve's axis: centre of the annulus, unit direction from the ventricle to the aorta.
geometry_msgs/Point centre
geometry_msgs/Vector3 direction
