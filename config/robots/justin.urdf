<?xml version="1.0"?>
<robot name="justin">
  <link name="world"/>
</robot>
