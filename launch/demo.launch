<launch>
  <!-- The sample world's maps built at start-up, shown in rviz. -->
  <arg name="rviz" default="true"/>
  <arg name="probability_data_file" default="MapData/"/>
  <include file="$(find map_builder)/launch/map_builder.launch">
    <arg name="probability_data_file" value="$(arg probability_data_file)"/>
    <arg name="initial_grid" value="$(find map_builder)/config/demo_grid.yaml"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
</launch>
