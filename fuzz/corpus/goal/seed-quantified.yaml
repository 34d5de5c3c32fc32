all:
- forall: '$p: skiros:Part'
  then:
  - :kit skiros:contain $p
