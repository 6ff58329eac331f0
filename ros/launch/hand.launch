<!-- openhand_node on the Model O over Dynamixel servos (docs/lab-guide.md first; docs/ros.md).
     roslaunch openhand_node hand.launch [servo_port:=/dev/model_o] [hardware:=hal/config/model_o_mx28.yaml]
     [camera:=2 calibration:=lab/c920.xml]   (default: the hardware file's camera) -->
<launch>
  <arg name="params" default="$(find openhand_node)/param/model_o_xm430.yaml"/>
  <arg name="servo_port" default="/dev/ttyUSB0"/>
  <arg name="hardware" default="hal/config/model_o_xm430.yaml"/>
  <arg name="camera" default=""/>
  <arg name="calibration" default=""/>
  <node pkg="openhand_node" name="openhandNode" type="openhand_node" output="screen" required="true">
    <rosparam command="load" file="$(arg params)"/>
    <param name="servo_port" value="$(arg servo_port)"/>
    <param name="hardware" value="$(arg hardware)"/>
    <param if="$(eval camera != '')" name="camera" type="str" value="$(arg camera)"/>
    <param if="$(eval calibration != '')" name="calibration" type="str" value="$(arg calibration)"/>
  </node>
</launch>
