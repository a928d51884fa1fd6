; Symbolic table rearrangement (Shapiro 2015, thesis §4.2), as a correct ADL domain.
;
; The thesis's operator list keeps its names (GraspBlock, PlaceBlockOnBlock,
; PlaceBlockOnTable, PlaceBlockNextToBlock) and predicates (On, Graspable,
; RobotIsGrasping, NextTo) but has typos and gaps; the corrections:
;  * GraspBlock: the precondition reads "RobotIsGrasping(block)" where
;    "not RobotIsGrasping" is meant; added "the hand is empty" (nothing is
;    grasped) and "nothing is on the block".
;  * the Place operators' postconditions read "RobotIsGrasping(block)": a
;    place releases the block, so "not RobotIsGrasping(block1)"; their
;    preconditions name "block" where "block1" is meant.
;  * PlaceBlockOnBlock and PlaceBlockNextToBlock: the two blocks differ.
;  * NextTo is symmetric (as its geometric test is): GraspBlock clears it in
;    both directions, PlaceBlockNextToBlock sets it in both.
; Every predicate is evaluated from geometry in each start state (the
; problem's :init is replaced by what holds there): see hcsp/manipulation/predicates.py.
(define (domain table-rearrangement)
  (:requirements :typing :negative-preconditions :equality
                 :universal-preconditions :conditional-effects)
  (:types block table - object)
  (:predicates
    (On ?a - block ?b - object)        ; ?a rests on ?b's top
    (Graspable ?a - object)            ; ?a is a movable block
    (RobotIsGrasping ?a - block)       ; ?a is held by the hand
    (NextTo ?a - block ?b - block))    ; both on one support, close together

  (:action GraspBlock
    :parameters (?block - block)
    :precondition (and (Graspable ?block)
                       (forall (?o - block) (not (RobotIsGrasping ?o)))
                       (forall (?o - block) (not (On ?o ?block))))
    :effect (and (RobotIsGrasping ?block)
                 (forall (?o - block) (and (not (NextTo ?block ?o)) (not (NextTo ?o ?block))))
                 (forall (?o - object) (not (On ?block ?o)))))

  (:action PlaceBlockOnBlock
    :parameters (?block1 - block ?block2 - block)
    :precondition (and (RobotIsGrasping ?block1)
                       (not (= ?block1 ?block2))
                       (forall (?o - block) (not (On ?o ?block2))))
    :effect (and (not (RobotIsGrasping ?block1)) (On ?block1 ?block2)))

  (:action PlaceBlockOnTable
    :parameters (?block - block ?table - table)
    :precondition (RobotIsGrasping ?block)
    :effect (and (not (RobotIsGrasping ?block)) (On ?block ?table)))

  (:action PlaceBlockNextToBlock
    :parameters (?block1 - block ?block2 - block ?table - table)
    :precondition (and (RobotIsGrasping ?block1)
                       (not (= ?block1 ?block2))
                       (On ?block2 ?table))
    :effect (and (not (RobotIsGrasping ?block1))
                 (On ?block1 ?table)
                 (NextTo ?block1 ?block2)
                 (NextTo ?block2 ?block1))))
