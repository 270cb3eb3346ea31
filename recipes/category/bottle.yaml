# The bottle category field: trained on 13 of the 17 shared ACRONYM bottles, evaluated
# with the Table I protocol on the other 4: the Table I bottle (Bottle_10d3) and the first three
# ids in sorted order after it. Settings: recipes/category/base.yaml.
#   build/apps/ngdf run recipes/category/bottle.yaml
# Results and wall times: docs/experiments/category.md ("Category fields").
base: base.yaml
name: category_bottle
workdir: ../../work/category_bottle
objects:
  categories: [Bottle]
  include: ["*"]
stages:
  pretrain:
    objects:
      - Bottle_3702fc385b6c7708fc33503fd88ecb34_0.005892218619902628
      - Bottle_3ae3a9b74f96fef28fe15648f042f0d9_0.0009644563249365577
      - Bottle_4b5f54fc4e629371cf078dc7b29022e6_0.007920563190269918
      - Bottle_6b810dbc89542fd8a531220b48579115_0.02731985561793818
      - Bottle_6d680415396d14d4d7c5502d4a22edf5_0.02814134632945973
      - Bottle_8099b9d546231dd27b9c6deef486a7d8_0.05768759500066256
      - Bottle_83fd5e88eca47f1dab298e30fc6f45ba_0.000734017932321882
      - Bottle_9afea0432f292379dc0e610397fef7f9_0.0009699377093480411
      - Bottle_a86d587f38569fdf394a7890920ef7fd_0.022478530465288797
      - Bottle_c5e425b9b1f4f42b6d7d15cb5e1928e_0.020097786430002023
      - Bottle_cd418bf69c286701e301960cce35ab79_0.005769555809677426
      - Bottle_d7305324e9dd49eccee5e41d780064a2_0.020080566516442626
      - Bottle_dc0926ce09d6ce78eb8e919b102c6c08_0.008781243490891297
  train:
    objects:
      - Bottle_3702fc385b6c7708fc33503fd88ecb34_0.005892218619902628
      - Bottle_3ae3a9b74f96fef28fe15648f042f0d9_0.0009644563249365577
      - Bottle_4b5f54fc4e629371cf078dc7b29022e6_0.007920563190269918
      - Bottle_6b810dbc89542fd8a531220b48579115_0.02731985561793818
      - Bottle_6d680415396d14d4d7c5502d4a22edf5_0.02814134632945973
      - Bottle_8099b9d546231dd27b9c6deef486a7d8_0.05768759500066256
      - Bottle_83fd5e88eca47f1dab298e30fc6f45ba_0.000734017932321882
      - Bottle_9afea0432f292379dc0e610397fef7f9_0.0009699377093480411
      - Bottle_a86d587f38569fdf394a7890920ef7fd_0.022478530465288797
      - Bottle_c5e425b9b1f4f42b6d7d15cb5e1928e_0.020097786430002023
      - Bottle_cd418bf69c286701e301960cce35ab79_0.005769555809677426
      - Bottle_d7305324e9dd49eccee5e41d780064a2_0.020080566516442626
      - Bottle_dc0926ce09d6ce78eb8e919b102c6c08_0.008781243490891297
  levelset:
    objects:
      - Bottle_10d3d5961e00b2133ff038bc77759685_0.015613054513295678
      - Bottle_1d4093ad2dfad9df24be2e4f911ee4af_0.00037729937993450367
      - Bottle_20b7adb178ea2c71d8892a9c05c4aa0e_0.016952118197404522
      - Bottle_3108a736282eec1bc58e834f0b160845_0.014738534305634038
