<library path="lib/libmap_builder_nodelet">
  <class name="map_builder/MapBuilderNodelet" type="map_builder::MapBuilderNodelet" base_class_type="nodelet::Nodelet">
    <description>Builds 3D, OctoMap and 2D maps of the environment model on set_grid, and archives probability grids.</description>
  </class>
</library>
