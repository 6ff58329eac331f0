<?xml version="1.0"?>
<opencv_storage>
<cameraResolution>640 480</cameraResolution>
<cameraMatrix type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt>
<data>612.5 0. 321.25 0. 611. 238.75 0. 0. 1.</data></cameraMatrix>
<dist_coeffs type_id="opencv-matrix"><rows>1</rows><cols>5</cols><dt>d</dt>
<data>0.11 -0.23 0.001 -0.002 0.05</data></dist_coeffs>
</opencv_storage>
