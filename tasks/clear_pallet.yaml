# Move every part from the pallet into compartment B, one pick and place at a time.
#
# repeat_until {until: failure} runs its child again and again and succeeds as soon as the
# child fails. The pick fails with a pre-condition failure once no part is left on the
# pallet, which is exactly how this task is meant to end: the run prints that last pick as a
# check answered no ("○ common:WmPick ... — no: ..."), and the task succeeds.
#
# Caveat: any failure of the child ends the loop the same way. The place is wrapped in a
# retry, but a place that still fails would also end the task "successfully" with a part left
# in the gripper; that place prints red and the summary counts it as failed (a retried
# failure is never an answered check).
#
#   skiros run tasks/clear_pallet.yaml
name: clear the pallet
scene: kitting_lab.ttl
robot: ":robot"

params:
  part: null
  gripper: ":gripper"
  pallet: ":pallet"
  bin: ":compartment_b"

tree:
  repeat_until:
    until: failure              # "until the pallet is empty": the pick's pre-condition fails
    max_repeats: 100            # a bound, in case a skill never fails
    child:
      sequence:
        - skill: common:WmPick
          label: pick from the pallet
          params: {gripper: $gripper, location: $pallet}
          remap: {object: part}
        - retry:
            attempts: 2
            child:
              skill: common:WmPlace
              label: place into the bin
              params: {gripper: $gripper, target: $bin}
              remap: {object: part}
