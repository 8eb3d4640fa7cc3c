<launch>
  <!-- The maps of a Gazebo world, fitted and built at start-up, latched before the simulation's
       robot moves. A simulation launch file adds one include beside gazebo_ros's empty_world.launch,
       with the same world_name:

         <include file="$(find map_builder)/launch/world_maps.launch">
           <arg name="world_name" value="$(arg world_name)"/>
           <arg name="exclude_models" value="my_robot"/>
         </include>

       world_name goes to map_model as it is: a path, or a name such as worlds/empty.world that
       gzserver finds through GAZEBO_RESOURCE_PATH. The grid is initial_grid {fit: true, grid_size,
       margin}: the world's finite geometry plus the margin, on the cell lattice, origin_z set by
       the ground plane (doc/contract.md section 1, "The fitted grid"). -->
  <arg name="world_name" default="worlds/empty.world" doc="the world, as gazebo_ros's empty_world.launch takes it"/>
  <arg name="grid_size" default="0.05" doc="cell edge [m]"/>
  <arg name="margin" default="0.5" doc="free space kept around the world's geometry on every side [m]"/>
  <arg name="origin_z" default="" doc="origin_z, a multiple of grid_size [m]; empty: from the ground plane, else from a floor at z = 0 (a floor elsewhere needs it)"/>
  <arg name="z_min" default="" doc="lowest height the grid covers [m]; empty: the geometry's lowest point minus the margin"/>
  <arg name="z_max" default="" doc="highest height the grid covers [m]; empty: the geometry's highest point plus the margin"/>
  <arg name="ground_clearance" default="0.0" doc="2D map: geometry lower than this above origin_z is ignored [m]"/>
  <arg name="projection_max_height" default="0.0" doc="2D map: geometry higher than this above origin_z is ignored [m]; 0 = none"/>
  <arg name="exclude_models" default="" doc="models left out of the map (the robot): names or glob patterns, separated by commas or spaces"/>
  <arg name="geometry_source" default="collision" doc="collision or visual"/>
  <arg name="frame_id" default="map" doc="frame of every map"/>
  <arg name="node_name" default="map_builder" doc="the node's name (its services and topics live in the launch file's namespace)"/>
  <arg name="probability_data_file" default="MapData/" doc="archive directory or .map file"/>
  <arg name="config" default="$(find map_builder)/config/map_builder.yaml" doc="parameter file loaded first"/>

  <node pkg="map_builder" type="map_builder_node" name="$(arg node_name)" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="map_model" value="$(arg world_name)"/>
    <!-- "robot, person_*" becomes the list ['robot', 'person_*']. -->
    <rosparam param="exclude_models" subst_value="true">$(eval str(arg('exclude_models').replace(',', ' ').split()))</rosparam>
    <param name="geometry_source" value="$(arg geometry_source)"/>
    <param name="ground_clearance" value="$(arg ground_clearance)"/>
    <param name="projection_max_height" value="$(arg projection_max_height)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="probability_data_file" value="$(arg probability_data_file)"/>
    <!-- {fit: true, grid_size: g, margin: m} plus origin_z, z_min and z_max where given. -->
    <rosparam param="initial_grid" subst_value="true">$(eval '{fit: true, grid_size: %s, margin: %s%s%s%s}' % (arg('grid_size'), arg('margin'), ', origin_z: %s' % arg('origin_z') if str(arg('origin_z')) != '' else '', ', z_min: %s' % arg('z_min') if str(arg('z_min')) != '' else '', ', z_max: %s' % arg('z_max') if str(arg('z_max')) != '' else ''))</rosparam>
  </node>
</launch>
