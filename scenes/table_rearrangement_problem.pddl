; The §4.2 problem: blocks A, B, C on table T.
; :init is the thesis's start (NextTo written both ways, as it is symmetric);
; the PDDL action replaces it with the atoms that hold geometrically in each
; start state, so it documents the scene rather than drives the plan.
(define (problem table-rearrangement-3)
  (:domain table-rearrangement)
  (:objects A B C - block
            T - table)
  (:init (On A T) (On B T) (NextTo A B) (NextTo B A) (On C A)
         (Graspable A) (Graspable B) (Graspable C))
  (:goal (and (On A T) (On C T) (NextTo C A) (On B C))))
