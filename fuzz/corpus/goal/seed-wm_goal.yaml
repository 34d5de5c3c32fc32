- all:
  - object: $alt
    relation: skiros:contain
    subject: :compartment_a
  some:
    alt: kit:Alternator
- object: :compressor_1
  relation: skiros:contain
  subject: :compartment_b
- not:
    all:
    - object: $part
      relation: skiros:contain
      subject: :gripper
    some:
      part: skiros:Part
