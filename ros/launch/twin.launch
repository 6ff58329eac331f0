<!-- openhand_node on ijpf's Bullet twin: the scenario's object grasped, paced to the wall clock.
     roslaunch openhand_node twin.launch [scenario:=icra_c] [seed:=3] -->
<launch>
  <arg name="scenario" default="heart_small"/>
  <arg name="seed" default="1"/>
  <arg name="params" default="$(find openhand_node)/param/model_o_twin.yaml"/>
  <node pkg="openhand_node" name="openhandNode" type="openhand_node" output="screen" required="true">
    <rosparam command="load" file="$(arg params)"/>
    <param name="scenario" value="$(arg scenario)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
</launch>
