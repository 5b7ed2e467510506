<launch>
  <!-- armdyn: the push scenario with armdyn's controller node and simulator node.
       clock: sim (lockstep on /clock, deterministic) or wall; command_form: array
       (/<robot>/effort_command) or joint (/<robot>/<joint>_effort_controller/command);
       overrides: scenario fields as JSON; result: a directory for log.npz and result.json. -->
  <arg name="clock" default="sim"/>
  <arg name="command_form" default="array"/>
  <arg name="overrides" default="{}"/>
  <arg name="result" default=""/>
  <param name="use_sim_time" value="$(eval arg('clock') == 'sim')"/>
  <node name="armdyn_sim" pkg="armdyn" type="armdyn_sim" required="true" output="screen"
        args="push --clock $(arg clock) --overrides '$(arg overrides)' --result '$(arg result)'"/>
  <node name="armdyn_controller" pkg="armdyn" type="armdyn_controller" output="screen"
        args="push --clock $(arg clock) --command-form $(arg command_form) --overrides '$(arg overrides)'"/>
</launch>
