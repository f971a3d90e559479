<?xml version="1.0"?>
<robot name="${xacro.load_yaml('/etc/passwd')}" xmlns:xacro="http://wiki.ros.org/xacro">
  <link name="base_link"/>
</robot>
