#!/bin/bash
# three interleaved runs: tauto + t62anim + city walk (autogate session)
B=/work/wt-autogate/build/cli/cad2sg
cd /work/wt-autogate
for n in 1 2 3; do
  D=/tmp/ag/r$n; mkdir -p $D
  for f in picker.glb bigcity.glb f1anim.glb f1anim.anim.json city.glb top.json; do ln -sfn /tmp/ag/$f $D/$f; done
  uptime > $D/start.uptime
  bench/occlusion_tables.sh $B $D 20 "tauto t62anim" 3 > $D/tables.log 2>&1
  uptime > $D/city.uptime
  $B bench $D/city.glb --path walk --size 800x600 --frames 20 --warmup 3 --cull vfc --cull vfc,odt --cull vfc,hiz --cull vfc,chc++ --cull vfc,auto --json $D/city_walk.json > $D/city_walk.txt 2>&1
  uptime > $D/end.uptime
done
echo ALLDONE > /tmp/ag/runall.done
