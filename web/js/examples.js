// Example timelines for the Examples menu, in the timeline JSON of docs/timeline-format.md.
// The first two are the README's and docs' examples; all are short enough to generate quickly.

export const EXAMPLES = [
  {
    label: 'Walk + wave',
    timeline: {
      name: 'walk and wave',
      tracks: [
        {name: 'locomotion',
         intervals: [{text: 'walking forward', start: 0, end: 7, bodyparts: ['legs']}]},
        {name: 'arms',
         intervals: [{text: 'wave the right hand', start: 3, end: 5, bodyparts: ['right arm']}]},
      ],
    },
  },
  {
    label: 'Walk, then run',
    timeline: {
      name: 'walk then run',
      tracks: [{name: 'locomotion',
                intervals: [
                  {text: 'walking forward', start: 0, end: 4, bodyparts: ['legs']},
                  {text: 'running forward', start: 4, end: 8, bodyparts: ['legs']},
                ]}],
    },
  },
  {
    label: 'Circle + raise arms',
    timeline: {
      name: 'circle and arms',
      tracks: [
        {name: 'locomotion',
         intervals: [{text: 'walking in a circle', start: 0, end: 8, bodyparts: ['legs']}]},
        {name: 'arms',
         intervals: [{text: 'raising both arms in the air', start: 2, end: 5,
                      bodyparts: ['left arm', 'right arm']}]},
      ],
    },
  },
  {
    label: 'Walk, look, punch (3 tracks)',
    timeline: {
      name: 'walk look punch',
      tracks: [
        {name: 'legs',
         intervals: [
           {text: 'walking forward', start: 0, end: 5, bodyparts: ['legs']},
           {text: 'standing still', start: 5, end: 8, bodyparts: ['legs', 'spine']},
         ]},
        {name: 'head', intervals: [{text: 'look to the left', start: 1, end: 3,
                                    bodyparts: ['head']}]},
        {name: 'arms', intervals: [{text: 'punch with the right hand', start: 5.5, end: 7.5,
                                    bodyparts: ['right arm']}]},
      ],
    },
  },
  {
    label: 'Jump, then sit down',
    timeline: {
      name: 'jump then sit',
      tracks: [{name: 'body',
                intervals: [
                  {text: 'jumping up and down', start: 0, end: 3,
                   bodyparts: ['legs', 'spine', 'left arm', 'right arm']},
                  {text: 'sitting down on a chair', start: 3, end: 7,
                   bodyparts: ['legs', 'spine']},
                ]}],
    },
  },
];
