<?xml version="1.0"?>
<robot name="${10**10**8}" xmlns:xacro="http://wiki.ros.org/xacro">
  <link name="base_link"/>
</robot>
