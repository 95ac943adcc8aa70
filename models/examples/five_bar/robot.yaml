closed_loop: [['closedloop_A', 'closedloop_B']]
type: ['3d']
name_mot: ['mot1', 'mot2']
