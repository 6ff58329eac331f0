<!-- openhand_node on the Model O over Dynamixel servos (docs/lab-guide.md first).
     roslaunch openhand_node hand.launch [servo_port:=/dev/model_o] [hardware:=hal/config/model_o_mx28.yaml] -->
<launch>
  <arg name="params" default="$(find openhand_node)/param/model_o_xm430.yaml"/>
  <arg name="servo_port" default="/dev/ttyUSB0"/>
  <arg name="hardware" default="hal/config/model_o_xm430.yaml"/>
  <node pkg="openhand_node" name="openhandNode" type="openhand_node" output="screen" required="true">
    <rosparam command="load" file="$(arg params)"/>
    <param name="servo_port" value="$(arg servo_port)"/>
    <param name="hardware" value="$(arg hardware)"/>
  </node>
</launch>
