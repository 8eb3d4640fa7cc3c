<launch>
  <!-- map_builder: builds the maps of an environment model on set_grid.
       manager:=NAME loads the nodelet into an existing nodelet manager; empty runs the node. -->
  <arg name="model" default="" doc="environment model (empty: the bundled sample world)"/>
  <arg name="probability_data_file" default="MapData/" doc="archive directory or .map file"/>
  <arg name="config" default="$(find map_builder)/config/map_builder.yaml" doc="parameter file"/>
  <arg name="manager" default="" doc="nodelet manager to load into; empty: stand-alone node"/>
  <arg name="rviz" default="false" doc="open rviz with config/map_builder.rviz"/>
  <arg name="initial_grid" default="" doc="optional YAML file setting ~initial_grid"/>

  <node if="$(eval manager == '')" pkg="map_builder" type="map_builder_node" name="map_builder" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval initial_grid != '')" command="load" file="$(arg initial_grid)"/>
    <param if="$(eval model != '')" name="map_model" value="$(arg model)"/>
    <param name="probability_data_file" value="$(arg probability_data_file)"/>
  </node>

  <node unless="$(eval manager == '')" pkg="nodelet" type="nodelet" name="map_builder"
        args="load map_builder/MapBuilderNodelet $(arg manager)" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval initial_grid != '')" command="load" file="$(arg initial_grid)"/>
    <param if="$(eval model != '')" name="map_model" value="$(arg model)"/>
    <param name="probability_data_file" value="$(arg probability_data_file)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="map_builder_rviz" args="-d $(find map_builder)/config/map_builder.rviz"/>
</launch>
