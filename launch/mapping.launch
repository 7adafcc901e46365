<!-- The mapping nodelet in an existing manager: local_map + registration_report in; map, map_metadata,
     map_updates, occlusion_boundary(_markers), octomap_voxels, octomap_cloud out; static_map,
     mapping/save_map and mapping/reset_map services. -->
<launch>
  <arg name="manager"/>
  <arg name="config" default="$(find trinocular_nbv)/config/mapping.yaml"/>
  <arg name="map_frame" default="map"/>
  <arg name="map_basename" default="map"/>
  <arg name="publish_voxels" default="true"/>

  <node pkg="nodelet" type="nodelet" name="mapping" args="load trinocular_nbv/mapping $(arg manager)"
        output="screen">
    <rosparam file="$(arg config)" command="load"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="map_basename" value="$(arg map_basename)"/>
    <param name="publish_voxels" value="$(arg publish_voxels)"/>
  </node>
</launch>
